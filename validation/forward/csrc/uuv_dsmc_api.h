/* The double API of the forward experiment's shim: see shim_api.h. */
#include "shim_api.h"
