/* Internal to src/optimize: the flip-open stage (flip.c) and shared helpers. */
#ifndef MG_OPT_FLIP_H
#define MG_OPT_FLIP_H

#include "migumi/analysis.h"
#include "migumi/optimize.h"

typedef struct opt_flip_report {
    int passes;    /* Gauss-Seidel passes run */
    size_t grown;  /* cut updates that grew a cut */
} opt_flip_report;

/* The flip-open result of the design j at radius r (per-cut radii apply): `out` must be a
 * clone of j; every cut with a radius > 0 gets the profile dilate(polyarc(g), r_c), or
 * open(profile, r_c) when its mill path g is empty. Millable as written. */
mg_status opt_flip(const mg_joint *j, double r, mg_joint *out, opt_flip_report *rep, mg_error *err);

/* dilate(polyarc(g), r) as a CSG tree (the XOR of the loops = the even-odd region);
 * NULL when out of memory. g must have at least one loop. */
mg_csg *opt_dilated_profile(const mg_shape *g, double r);
/* open(profile, r) around a cut's profile (in place). */
mg_status opt_wrap_open(mg_cut *c, double r, mg_error *err);

#endif
