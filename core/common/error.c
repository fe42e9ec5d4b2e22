/** @file error.c  @brief Messages for gp_status. */
#include "gp_error.h"

const char *gp_strerror(gp_status status)
{
    switch (status) {
    case GP_OK:         return "success";
    case GP_EINVAL:     return "invalid argument";
    case GP_ENOTFINITE: return "value is not a finite number";
    case GP_ERANGE:     return "value outside the accepted range";
    case GP_ESIZE:      return "size outside the accepted range";
    case GP_EVARIANT:   return "unknown model variant";
    case GP_ENUMERIC:   return "numerical failure";
    }
    return "unknown status";
}
