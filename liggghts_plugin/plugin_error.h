// SPDX-License-Identifier: GPL-2.0-or-later
/* wetshear: one helper for the plugin's error messages with values in them: printf-style text
 * into a buffer, then LIGGGHTS' error->all (every rank stops with the same line).  Call it as
 * fail_all(error, FLERR, "liquid/migration: invalid %s = %g", name, v). */
#ifndef WETSHEAR_PLUGIN_ERROR_H
#define WETSHEAR_PLUGIN_ERROR_H

#include <cstdarg>
#include <cstdio>

#include "error.h"

namespace wetshear {

__attribute__((format(printf, 4, 5)))
inline void fail_all(LAMMPS_NS::Error *error, const char *file, int line, const char *fmt, ...)
{
  char msg[1024];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  error->all(file, line, msg);
}

}  // namespace wetshear

#endif
