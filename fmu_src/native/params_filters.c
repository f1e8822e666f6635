/* params_filters.c - EKF, SR, CF and NECF parameter vectors from plain settings (twins of the classes' _params()); included by fieldahrs_params.c. */
#include "fieldahrs_params.h"
