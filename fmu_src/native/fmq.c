/* fmq.c - FMQ with its ellipsoid fit and rest detector (fmq.py, magcal.py, rest.py); part of the one-unit kernel (fieldahrs_kernel.c). */
#include "fieldahrs_kernel.h"
