/* lanes.c - BatchFM lanes (batch.py); part of the one-unit kernel (fieldahrs_kernel.c). */
#include "fieldahrs_kernel.h"
