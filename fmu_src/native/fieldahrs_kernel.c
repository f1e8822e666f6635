/* The whole kernel as one translation unit (so that the compiler may inline across the files):
 * compile either this file alone, or each of the files it includes, never both. */
#include "trig.c"
#include "rotation.c"
#include "base.c"
#include "euler.c"
#include "magbias.c"
#include "fm.c"
