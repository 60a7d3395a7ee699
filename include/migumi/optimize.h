/* migumi optimize — the MiGumi co-optimisation of mill paths (project issue #6).
 *
 * Layer 1 (this header's core): a *slice problem*. One plane orthogonal to a tool
 * direction; K parts, each a fixed 2D region F_k (its stock section minus the cuts of
 * other directions, frozen); cuts i with a mill path g_i (a shape of line/arc loops
 * whose vertex coordinates and bulges are the optimisation variables) and a bit radius
 * r_i. The part's slice is
 *        P_k = F_k - U_{i in k} dilate(g_i, r_i)
 * so every result is millable by construction. The design (MXG_0) slice is
 *        D_k = F_k - U_{i in k} f_i          (f_i = the cut's design profile, r = 0).
 * The losses (surface gap L_S, mill-path distance L_P, occupancy L_occ, boundary L_B)
 * and their exact gradients are described in docs/optimize.md.
 *
 * Layer 2 (mg_joint_optimize): builds slice problems from a joint for every tool
 * direction, optimises them and writes the result back as a joint whose optimised cuts
 * hold dilate(polyarc(g), r) profiles.
 *
 * All lengths are millimetres. Everything is deterministic (fixed-order reductions, no
 * threads, no global state). */
#ifndef MIGUMI_OPTIMIZE_H
#define MIGUMI_OPTIMIZE_H

#include "migumi/common.h"
#include "migumi/geom2.h"
#include "migumi/mxg.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Progress: stage name, iteration (0-based), total iterations, current total loss. */
typedef void (*mg_opt_progress_fn)(void *user, const char *stage, int iter, int total, double loss);

typedef struct mg_opt_options {
    /* AdamW. lr is the coordinate step in mm: the paper's 0.003 in its 30 mm units is
     * 0.09 mm. Bulges are unitless and use lr / unit_mm (= 0.003 by default). */
    double lr;            /* 0.09 mm */
    double unit_mm;       /* 30: millimetres per paper unit (bulge learning rate = lr / unit_mm) */
    double beta1, beta2;  /* 0.9, 0.999 */
    double adam_eps;      /* 1e-8 */
    double weight_decay;  /* 0.01, decoupled, towards the initial iterate (not towards 0) */
    double lr_final;      /* 0.1: lr decays (cosine) to lr * lr_final over the hold phase */
    int iterations;       /* 250 */
    /* radius schedule: r(t) = r * (f0 + (1 - f0) * min(1, t / (ramp * T))) */
    double r_start;       /* f0 = 0.5 */
    double ramp;          /* 0.6 */
    /* loss weights: L = lambda_s L_S + lambda_p L_P + lambda_occ L_occ + lambda_b L_B + lambda_free L_F */
    double lambda_s, lambda_p, lambda_occ, lambda_b; /* 1, 1, 0.1, 50 */
    double lambda_free;   /* 1: walls outside the coupling region stay on the design wall */
    double clearance;     /* fit allowance (mm); 0. mo/odf: extra mill-path spacing in L_P;
                           * flip: a cut may also remove what lies within it of another
                           * part, so a gap of about this width opens at every interface a
                           * cut can reach (the first cut in file order gives way) */
    double spacing;       /* contour sample spacing (mm); 0 = r / 8 */
    double grid;          /* occupancy grid cell (mm); 0 = r / 4 */
    double alpha;         /* occupancy sigmoid sharpness (1/mm); 0 = 4 / grid */
    double omega;         /* coupling-region half width (mm); 0 = 1.5 r */
    double contact;       /* design contact threshold for frozen interfaces (mm); 0.3 */
    int max_halvings;     /* topology safeguard: step halvings before a step is dropped; 8 */
    int rebuild_every;    /* > 0: every N iterations, rebuild the paths whose removed region
                           * wants another topology (0, default: only on a rejected step) */
    bool no_new_cuts;     /* flip stage (and the gradient method's seeded cuts): never add a
                           * cut to a part (default false) */
    bool refine;          /* flip: then candidates from the result that fits (the flip
                           * method in other sweep orders and without new cuts), kept when
                           * one still fits with a lower D (default false) */
    bool refine_gradient; /* refine: also the gradient losses from the best candidate (about
                           * 4x the CPU of the other candidates; default false) */
    bool no_joint_guard;  /* mo/odf: skip the joint-level guard (the per-cut choice between
                           * the gradient result and MO by the exact 3D V; default false) */
    double entropy_threshold; /* 0.5: L_P entropy weighting (3+ parts): normalised top-2
                               * entropy above which a mill-path sample's weight ramps to 0
                               * (reached at +0.4); >= 1: off (docs/optimize.md §1.3) */
    double entropy_temp;  /* 0 = r_max: softmax temperature (mm) of that weighting */
    /* flip: setups of the new cuts (docs/optimize.md, "Setups"). A setup is one cut
     * direction of a part (the part clamped with that face up). New cuts take a direction
     * the part already has when one works, and only then a new one, within these rules: */
    bool allow_end_grain; /* false (default): no new direction faces a box stock's end
                           * grain (normal within 41 degrees of the box's unique longest
                           * axis: the board clamped upright) */
    int max_setups;       /* > 0: no new direction on a part that has this many setups */
    const mg_vec3 *directions; /* ndirections > 0: new directions only among these (part
                                * frame; unit within 1e-6 after normalising) */
    size_t ndirections;
    const double *bits;   /* flip: smaller bits (mm, > 0) the optimiser may give a cut
                           * that does not fit with its own (fewest changes first) */
    size_t nbits;
    mg_opt_progress_fn progress; /* may be NULL */
    void *progress_user;
    struct mg_memo *memo; /* flip: the memo of exact results (eval.h) the stage and its
                           * evaluations use (borrowed; NULL: its own); a memo only saves
                           * time, the result is the same */
} mg_opt_options;

void mg_opt_options_default(mg_opt_options *o);

/* ---- Layer 1: slice problems ---- */
typedef struct mg_slice_cut {
    size_t part;      /* index of the owning part */
    mg_shape design;  /* design profile f_i (region removed by the MXG_0 cut in this slice) */
    mg_shape path;    /* mill path g_i: the variables, updated in place by the optimiser */
    double radius;    /* target bit radius r_i (mm) */
    double start_radius; /* radius the path was initialised at: the schedule ramps from it to
                          * radius (0 or >= radius: no ramp); set by mg_slice_init_* */
    bool frozen;      /* held fixed (not a variable) */
} mg_slice_cut;

typedef struct mg_slice_part {
    mg_shape fixed;   /* F_k */
} mg_slice_part;

typedef struct mg_slice_problem {
    mg_slice_part *parts;
    size_t nparts;
    mg_slice_cut *cuts;
    size_t ncuts;
    double weight;    /* extrusion length the slice stands for (3D glue); 1 in 2D */
} mg_slice_problem;

/* Frees every shape and the arrays; leaves *p zeroed. */
void mg_slice_problem_free(mg_slice_problem *p);

/* Loss terms (unweighted values, and how many samples / grid points each used). */
enum { MG_TERM_S = 1, MG_TERM_P = 2, MG_TERM_OCC = 4, MG_TERM_B = 8, MG_TERM_FREE = 16, MG_TERM_ALL = 31 };
typedef struct mg_slice_terms {
    double surface, path, occ, boundary; /* L_S, L_P, L_occ, L_B */
    double free_wall;                    /* L_F: uncoupled walls vs the design wall */
    double total;                        /* weighted sum over the requested terms */
    size_t n_surface, n_path, n_occ, n_boundary, n_free;
} mg_slice_terms;

/* Variables: for every non-frozen cut, loop, vertex: x, y, bulge (in that order). */
size_t mg_slice_nvars(const mg_slice_problem *p);
void mg_slice_get_vars(const mg_slice_problem *p, double *x);
void mg_slice_set_vars(mg_slice_problem *p, const double *x);

/* Evaluate the requested terms (mask of MG_TERM_*) with the per-cut radii `radii`
 * (NULL = the targets r_i), and, if grad != NULL, d total / d vars (mg_slice_nvars
 * entries, overwritten). Exact derivatives: see docs/optimize.md. */
mg_status mg_slice_loss(const mg_slice_problem *p, const mg_opt_options *o, const double *radii,
                        unsigned terms, mg_slice_terms *out, double *grad, mg_error *err);

/* Initialise every non-frozen cut's path as erode(design, r_start * r_i) (MO mill path
 * at the schedule's first radius). A cut whose erosion at r_start * r_i has another
 * topology (loop or vertex count) than at r_i starts at r_i instead (no ramp: a path
 * cannot change topology during the optimisation). */
mg_status mg_slice_init_mo(mg_slice_problem *p, const mg_opt_options *o, mg_error *err);
/* ODF initialisation at r_start * r_i: Delta_i = f_i - open(f_i, r0) inside another part's
 * design slice is flipped into that part's nearest cut, then paths = erode(f', r0). */
mg_status mg_slice_init_odf(mg_slice_problem *p, const mg_opt_options *o, mg_error *err);

/* Topology safeguard: every path loop is finite, has >= 2 vertices, no segment shorter
 * than min_len, |bulge| <= 4, keeps a non-degenerate area, and no two segments of one
 * path cross (arcs tested through fine chords). */
bool mg_slice_paths_valid(const mg_slice_problem *p, double min_len);

/* The projection of a rejected step (docs/optimize.md §1.3): cut `cut`'s path rebuilt at
 * radius r from the region it removes, erode(dilate(g, r) ∪ air, r) within a box around g
 * and the design (air: outside every part, within r of the design). Inside every part
 * dilate(out, r) removes what dilate(g, r) does; out has no segment shorter than 0.05 r.
 * out->n == 0: no usable path. */
mg_status mg_slice_rebuild_path(const mg_slice_problem *p, size_t cut, double r, mg_shape *out, mg_error *err);

typedef struct mg_opt_report {
    mg_slice_terms initial;  /* at the target radii, before optimisation */
    mg_slice_terms final;    /* at the target radii, the selected iterate */
    int iterations;
    int best_iter;           /* selected iterate (iterations = the one after the last step) */
    int rejected_steps;      /* steps the topology safeguard rejected (the broken paths were rebuilt) */
    int halvings;            /* step halvings done by the safeguard */
    int rebuilds;            /* paths rebuilt from their removed region (rejections, new topologies) */
    double best_violation;   /* slice V (overlap + gap, mm^2, 0.25 mm grid) of the selected iterate; NAN: none */
} mg_opt_report;

/* Run AdamW with the radius schedule from the current paths (docs/optimize.md §1.3): the
 * radius advances only after accepted steps once the loss has settled; a step that breaks
 * a path (fold, crossing) makes that path be rebuilt from the region it removes
 * (erode(dilate(g, r) ∪ air, r), the same material inside every part), and every 25
 * iterations a path whose region wants another topology is rebuilt too. Keeps the iterate
 * with the lowest exact slice V among those at the final radius (ties: lowest loss). */
mg_status mg_slice_optimize(mg_slice_problem *p, const mg_opt_options *o, mg_opt_report *rep,
                            mg_error *err);

/* Violation areas at the target radii on a grid of cell `cell` (mm) over the parts:
 * overlap = area covered by two or more parts; gap = area of the design union covered
 * by no part. */
mg_status mg_slice_violation(const mg_slice_problem *p, double cell, double *overlap, double *gap,
                             mg_error *err);

/* ---- Layer 2: whole joints ---- */
typedef struct mg_joint_opt_report {
    size_t nslices;            /* slice problems optimised */
    size_t ncuts_optimised;
    size_t nslices_kept_mo;    /* slices whose optimum was worse than MO: MO kept there */
    size_t nslices_odf_baseline; /* gradient with ODF init: slices whose baseline (guard) was
                                  * ODF at the full radius, better than MO there */
    size_t nslices_restarted;  /* slices whose ramped descent lost to the baseline and ran once
                                * more from it at the target radius */
    double overlap_before, gap_before, overlap_after, gap_after; /* summed slice areas x weight (mm^3) */
    double loss_before, loss_after;
    /* flip stage (init "flip") */
    int flip_passes;           /* Gauss-Seidel passes over the cuts */
    size_t flip_grown;         /* cut updates that grew a cut */
    size_t flip_new_cuts;      /* cuts added to mating parts */
    /* fits (init "flip"): the result as written, checked (docs/optimize.md, "Fits") */
    bool fit_checked;
    bool assembles;            /* mg_assembly_check passes */
    bool fits;                 /* assembles and V < tau (with a clearance: overlap < 0.5 mm^3) */
    double fit_overlap, fit_gap, fit_violation, fit_deviation; /* exact, mm^3 */
    double assembly_overlap;   /* the first colliding step's overlap, or the largest (mm^3) */
    bool relief;               /* the relief pass was needed */
    size_t bit_changes;        /* cuts given a smaller bit */
    size_t new_setups;         /* new cuts along a direction their part had no cut along */
    char fit_reason[320];      /* why it does not fit ("" when it fits) */
    /* locks (init "flip"): the result as written at state 0, by mg_interlock_check
     * (docs/optimize.md, "Locks"); an attempt that fits is done only when it locks
     * wherever its design does */
    bool lock_checked;         /* the joint has assembly states: the test ran */
    bool design_locks;         /* the design locks at state 0 */
    bool locks;                /* the result locks at state 0 (tested when design_locks) */
    size_t lock_part;          /* design_locks && !locks: a part that does not lock */
    mg_vec3 lock_dir;          /* a direction it is free along that its path does not allow */
    char lock_reason[400];     /* design_locks && !locks: why ("" otherwise) */
    /* o->refine (flip): the gradient refinement of a result that fits */
    bool refine_tried, refined; /* tried (the flip result fits); kept (still fits, lower D) */
    double refine_V0, refine_D0, refine_V1, refine_D1; /* exact V, D: the flip result / the
                                                        * result kept (mm^3) */
    size_t refine_candidates;  /* candidates tried */
    char refine_from[40];      /* the candidate kept: "flip" (none lower), "parts reversed", ... */
    /* mo/odf: the joint-level guard (docs/optimize.md §2 step 9) */
    bool guard_checked;
    double guard_V_gradient, guard_V_mo, guard_V; /* exact 3D V (mm^3): the slice stage's result,
                                                   * MO, the guarded result (<= both) */
    size_t guard_mo_cuts;      /* design cuts that took their MO profile */
    size_t guard_dropped;      /* added (seeded) cuts dropped */
    size_t guard_alt_cuts;     /* cuts that took another candidate of the slice stage (the
                                * descent's, the restart's, the seed, ODF at r) */
    size_t guard_air_cuts;     /* of those, cuts that took their air opening */
    size_t guard_air_unmillable; /* air openings left out: not millable as written */
    size_t guard_evals;        /* exact 3D evaluations the per-cut choice made */
    bool guard_odf;            /* --init odf: the whole ODF model (millable as written and
                                * better) replaced the per-cut choice */
    double guard_V_odf;        /* its exact 3D V (mm^3), NAN when not millable as written */
} mg_joint_opt_report;

/* The optimisation methods. */
typedef enum mg_opt_method {
    MG_OPT_FLIP = 0,      /* the flip-open method (default) */
    MG_OPT_GRADIENT_MO,   /* the paper's gradient method, initialised from MO */
    MG_OPT_GRADIENT_ODF   /* the paper's gradient method, initialised from ODF */
} mg_opt_method;
/* "flip", "mo", "odf" (the CLI's --init words) and back; false when unknown. */
const char *mg_opt_method_name(mg_opt_method m);
bool mg_opt_method_parse(const char *s, mg_opt_method *out);

/* Optimise a joint at tool radius r (> 0). Returns a new joint (*out), millable as
 * written (MG_CUTS_AS_WRITTEN), whose tool radius is r (per-cut radius overrides kept). method:
 *   MG_OPT_FLIP: the flip-open stage (docs/optimize.md): starting from MO, every
 *       cut grows, by Gauss-Seidel passes, to the largest r-open region that removes no
 *       material only its own part holds (so no gap opens and the overlap only shrinks);
 *       then, where a residual remains, new cuts along the same direction are tried on the
 *       mating parts (not with o->no_new_cuts). Cuts are written as dilate(polyarc(g), r).
 *   MG_OPT_GRADIENT_MO / _ODF: the paper's gradient method on equivalence-set slices, initialised from
 *       MO or ODF (see mg_slice_init_odf); cuts in some slice problem hold
 *       dilate(polyarc(g), r) profiles. */
mg_status mg_joint_optimize(const mg_joint *j, double r, mg_opt_method method, const mg_opt_options *o,
                            mg_joint **out, mg_joint_opt_report *rep, mg_error *err);

/* ---- the benchmark runner (src/optimize/bench.c; `migumi bench`) ---- */
typedef enum mg_bench_method {
    MG_BENCH_DESIGN = 0, MG_BENCH_MO, MG_BENCH_ODF, MG_BENCH_DOGBONE, MG_BENCH_TBONE,
    MG_BENCH_OURS,       /* mg_joint_optimize with opts.init (flip by default) */
    MG_BENCH_GRADIENT,   /* the paper's full gradient method: ODF initialisation at r_start r */
    /* its ablations (paper Table 2): one component removed each */
    MG_BENCH_GRAD_NO_S,    /* lambda_s = 0 */
    MG_BENCH_GRAD_NO_P,    /* lambda_p = 0 */
    MG_BENCH_GRAD_NO_OCC,  /* lambda_occ = 0 */
    MG_BENCH_GRAD_NO_RAMP, /* r_start = 1: the target radius from the start */
    MG_BENCH_GRAD_NO_ODF,  /* MO initialisation */
    MG_BENCH_COUNT
} mg_bench_method;
/* "design", "mo", "odf", "dogbone", "tbone", "ours", "gradient", "gradient-no-ls",
 * "gradient-no-lp", "gradient-no-locc", "gradient-no-ramp", "gradient-no-odf". */
const char *mg_bench_method_name(mg_bench_method m);

typedef struct mg_bench_opts {
    double radius, tau;      /* bit radius (mm); coupling threshold (mm^3, 0: MG_TAU_DEFAULT) */
    int voxels, iterations;  /* voxel grid of the metrics; AdamW iterations (0: default) */
    mg_opt_method init;      /* the method of 'ours' */
    double bit;              /* > 0: a smaller bit 'ours' may use */
    bool refine;             /* 'ours' (flip) with the gradient refinement (o->refine) */
    bool want[MG_BENCH_COUNT];
} mg_bench_opts;
/* r = MG_DEFAULT_TOOL_RADIUS, tau default, 32 voxels, every method but 'gradient' and its
 * ablations. */
mg_bench_opts mg_bench_opts_default(void);

typedef struct mg_bench_cell {
    bool run;             /* the method was asked for */
    bool ok;              /* evaluated */
    bool unavailable;     /* not implemented / failed to produce a joint */
    bool millable, coupled;
    bool assembles, fits; /* the assembly check on the model; fits = assembles and coupled */
    size_t setups, bits;  /* distinct cut directions summed over the parts; distinct cut radii */
    double V, D, secs;
    char error[300];
} mg_bench_cell;

typedef struct mg_bench_row {
    char name[128];
    mg_bench_cell m[MG_BENCH_COUNT];
    char end_grain[128]; /* the parts whose file allows end-grain setups (`allow
                          * end_grain`): "" none, "every part", or names, comma-separated */
} mg_bench_row;

/* Load the joint at path and run every method asked for (errors land in the cells). */
void mg_bench_joint_file(const char *path, const mg_bench_opts *o, mg_bench_row *row);

typedef struct mg_bench_summary {
    size_t n, evaluated, millable, coupled, failed, assembles, fits;
    double medV, medD, total;
} mg_bench_summary;
/* Counts over the rows and medians of V, D over the evaluated joints, for method m. */
void mg_bench_summarise(const mg_bench_row *rows, size_t n, mg_bench_method m, mg_bench_summary *s);
/* The paper's %M, %C_tau (Table 1) and median V, D (Table 2, the ablation rows for the
 * ablation methods) for a method; NAN = none. */
void mg_bench_paper_values(mg_bench_method m, double *pm, double *pc, double *pv, double *pd);

#ifdef __cplusplus
}
#endif
#endif
