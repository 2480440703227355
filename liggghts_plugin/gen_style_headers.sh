#!/bin/sh
# SPDX-License-Identifier: GPL-2.0-or-later
# Generate the style_*.h and version_liggghts.h headers that Debian's /usr/include/liggghts
# lacks, the way upstream src/Make.sh does it: each style_X.h #includes every header of the
# installed tree that contains the style macro.  Usage: gen_style_headers.sh INCDIR OUTDIR
set -eu
inc=${1:-/usr/include/liggghts}
out=${2:-build/include}
mkdir -p "$out"
[ -f "$inc/contact_models.h" ] || { echo "gen_style_headers: $inc/contact_models.h not found (install libliggghts-dev)" >&2; exit 1; }

style() {   # macro  header-prefix  style-name
  tmp="$out/style_$3.h.tmp"
  : > "$tmp"
  for f in $(cd "$inc" && grep -sl "$1" "$2"*.h | sort); do
    echo "#include \"$f\"" >> "$tmp"
  done
  if [ -f "$out/style_$3.h" ] && cmp -s "$tmp" "$out/style_$3.h"; then rm -f "$tmp"; else mv "$tmp" "$out/style_$3.h"; fi
}
style ANGLE_CLASS            angle_             angle
style ATOM_CLASS             atom_vec_          atom
style BODY_CLASS             body_              body
style BOND_CLASS             bond_              bond
style COMMAND_CLASS          ""                 command
style COMPUTE_CLASS          compute_           compute
style DIHEDRAL_CLASS         dihedral_          dihedral
style DUMP_CLASS             dump_              dump
style FIX_CLASS              fix_               fix
style IMPROPER_CLASS         improper_          improper
style INTEGRATE_CLASS        ""                 integrate
style KSPACE_CLASS           ""                 kspace
style MINIMIZE_CLASS         min_               minimize
style PAIR_CLASS             pair_              pair
style SURFACE_MODEL          surface_model_     surface_model
style NORMAL_MODEL           normal_model_      normal_model
style TANGENTIAL_MODEL       tangential_model_  tangential_model
style COHESION_MODEL         cohesion_model_    cohesion_model
style ROLLING_MODEL          rolling_model_     rolling_model
style READER_CLASS           reader_            reader
style REGION_CLASS           region_            region
style SPH_KERNEL_CLASS       sph_kernel_        sph_kernel
style MESHMODULE_CLASS       mesh_module_       mesh_module
style MESHMOVER_CLASS        mesh_mover_        mesh_mover
# The whitelist of pre-instantiated contact-model combinations is compiled into libliggghts;
# the plugin instantiates its own combinations, so its copy is empty.
[ -f "$out/style_contact_model.h" ] || : > "$out/style_contact_model.h"
ver=$(dpkg-query -W -f='${Version}' liggghts 2>/dev/null || echo unknown)
echo "#define LIGGGHTS_VERSION \"Debian $ver (headers of $inc)\"" > "$out/version_liggghts.h.tmp"
if cmp -s "$out/version_liggghts.h.tmp" "$out/version_liggghts.h" 2>/dev/null; then rm -f "$out/version_liggghts.h.tmp"; else mv "$out/version_liggghts.h.tmp" "$out/version_liggghts.h"; fi
