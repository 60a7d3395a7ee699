/* Internal to src/optimize: the flip-open stage (flip.c) and shared helpers. */
#ifndef MG_OPT_FLIP_H
#define MG_OPT_FLIP_H

#include "migumi/analysis.h"
#include "migumi/optimize.h"

typedef struct opt_flip_report {
    int passes;    /* Gauss-Seidel passes run */
    size_t grown;  /* cut updates that grew a cut */
    size_t new_cuts; /* cuts added to mating parts */
    size_t new_setups; /* of those, cuts along a direction their part had no cut along */
    size_t relieved; /* cut updates of the relief pass */
} opt_flip_report;

/* The flip-open result of the design j at radius r (per-cut radii apply); with `relief`, a
 * last pass covers the overlap that remains with r-disks on each cut (dogbones, each down
 * to the lowest height of the overlap it takes, within a gap budget: a little gap for no
 * overlap). `out` must be a
 * clone of j; cuts are added to mating parts unless o->no_new_cuts; progress via
 * o->progress (stage "flip pass N" / "flip new cuts"); every cut with a radius > 0 gets the profile dilate(polyarc(g), r_c), or
 * open(profile, r_c) when its mill path g is empty. Millable as written. */
mg_status opt_flip(const mg_joint *j, double r, const mg_opt_options *o, bool relief, mg_joint *out, opt_flip_report *rep,
                   mg_error *err);

/* The same in steps, so that the relief pass continues the plain result (fit.c):
 * opt_flip_grow runs the passes and the new cuts on j (which must outlive the state),
 * opt_flip_relieve the relief pass on that state, opt_flip_write writes the state's
 * cuts into out (a clone of j) with the report so far; it may be called before and
 * after opt_flip_relieve. opt_flip = grow, relieve (with `relief`), write. memo (may be
 * NULL: the state makes its own): sections and layers through it. */
#define FLIP_MEMO_VERTS ((size_t)4 << 20) /* vertices a memo of the stage holds (about 100 MB) */
typedef struct opt_flip_state opt_flip_state;
mg_status opt_flip_grow(const mg_joint *j, double r, const mg_opt_options *o, mg_memo *memo, opt_flip_state **out,
                        mg_error *err);
/* opt_flip_relieve: `overlap` is the state's exact overlap (mm^3; INFINITY: unknown);
 * *out says whether the state changed, or the relief stopped since the overlap left
 * would cost more than its gap budget (the state is then half relieved: drop it). */
typedef enum opt_relief_outcome {
    OPT_RELIEF_CHANGED,  /* disks went in (and the zero-gap pass after them ran) */
    OPT_RELIEF_SAME,     /* no disk went in: the state is as it was */
    OPT_RELIEF_HOPELESS  /* stopped: it cannot assemble */
} opt_relief_outcome;
mg_status opt_flip_relieve(opt_flip_state *s, const mg_opt_options *o, double overlap, opt_relief_outcome *out,
                           mg_error *err);
mg_status opt_flip_write(const opt_flip_state *s, mg_joint *out, opt_flip_report *rep, mg_error *err);
void opt_flip_state_free(opt_flip_state *s);

/* The flip-open result that fits (fit.c): plain, with the relief pass, then with the
 * smaller bits of o->bits; the best attempt with its report (rep may be NULL). */
mg_status opt_fit(const mg_joint *j, double r, const mg_opt_options *o, mg_joint **out, mg_joint_opt_report *rep,
                  mg_error *err);

/* dilate(polyarc(g), r) as a CSG tree (the XOR of the loops = the even-odd region);
 * NULL when out of memory. g must have at least one loop. */
mg_csg *opt_dilated_profile(const mg_shape *g, double r);
/* out = A p + t on every vertex (A orthogonal; a reflection reverses the loops so the
 * orientation stays outer = counter-clockwise). */
mg_status opt_shape_xform(const mg_shape *in, const double A[2][2], mg_vec2 t, mg_shape *out, mg_error *err);
/* p_C = A p_S + t between the 2D coordinates of two frames with (anti)parallel normals. */
void opt_frame_map(const mg_frame *S, const mg_frame *C, double A[2][2], mg_vec2 *t);

#endif
