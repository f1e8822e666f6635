/* image.c - versioned state images with a checksum; part of the one-unit kernel (fieldahrs_kernel.c). */
#include "fieldahrs_kernel.h"
