/* The whole kernel as one translation unit (so that the compiler may inline across the files):
 * compile either this file alone, or each of the files it includes, never both.  Here the
 * internal functions (FA_FUNC) are static, so only the entry points (FA_API) are exported. */
#define FA_UNITY 1
#include "trig.c"
#include "rotation.c"
#include "base.c"
#include "stale.c"
#include "guard.c"
#include "plausible.c"
#include "gating.c"
#include "euler.c"
#include "magbias.c"
#include "fm.c"
/* the other estimators, one file per method family */
#include "filters.c"
#include "necf.c"
/* FMQ with its linear algebra, ellipsoid fit and rest detector */
#include "linalg.c"
#include "magcal.c"
#include "rest.c"
#include "fmq.c"
/* the library's state images and BatchFM's lanes; the native FMU (FA_COMPACT) has its own image
 * (fmustate.c) and steps one instance */
#ifndef FA_COMPACT
#include "image.c"
#include "lanes.c"
#endif
/* the methods whose kernel is a unit of its own: their per-sample part (fieldahrs_methods.h) */
#define FA_METHOD_PART FA_PART_KERNEL
#include "fieldahrs_methods.h"
#undef FA_METHOD_PART
