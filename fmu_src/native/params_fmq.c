/* params_fmq.c - FMQ parameter vectors from plain settings (twin of FMQ._params()); included by fieldahrs_params.c. */
#include "fieldahrs_params.h"
