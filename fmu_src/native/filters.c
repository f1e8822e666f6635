/* filters.c - the per-sample front-end and the Euler filters EKF, SR, CF (base.py, euler.py, ekf.py, sr.py, cf.py); part of the one-unit kernel (fieldahrs_kernel.c). */
#include "fieldahrs_kernel.h"
