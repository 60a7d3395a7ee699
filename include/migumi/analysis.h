/* migumi analysis — millability and coupling of a joint at a bit radius, and the
 * baselines MO, ODF, dogbone and T-bone (issue #5). See docs/analysis.md.
 *
 * Evaluation semantics. A part is its stock minus its cuts; a cut removes the prism
 * { origin + x u + y v + z n : (x, y) in S, z >= -depth } where S, the region the cut
 * "actually removes", is
 *   - open(eval(profile), r_c) by default (the MXG_r semantics, r_c = the cut's radius
 *     in force, mg_cut_radius), which is millable by construction;
 *   - eval(profile) itself with MG_CUTS_AS_WRITTEN: the profile must be milled as written.
 *     Baseline outputs (ODF's flipped cuts, dogbone unions) are evaluated this way and
 *     their millability is what the test decides.
 * With radius 0 both coincide: the design (MXG_0).
 *
 * All volumes are in mm^3, lengths in mm, points in world coordinates of the state
 * analysed (millability points: the assembled frame). */
#ifndef MIGUMI_ANALYSIS_H
#define MIGUMI_ANALYSIS_H

#include "migumi/common.h"
#include "migumi/geom2.h"
#include "migumi/mxg.h"
#include "migumi/eval.h"

#ifdef __cplusplus
extern "C" {
#endif

#define MG_MILL_EPS_DEFAULT 0.01   /* mm: Hausdorff threshold of the Minkowski test */
#define MG_TAU_DEFAULT 135.0       /* mm^3: coupled when violation < tau */
#define MG_VOXELS_DEFAULT 256      /* cells across the smallest extent of the joint */
#define MG_VOXEL_SAMPLES_DEFAULT 2 /* k: k^3 stratified sample points per voxel */

/* ---- millability (Proposition 1.1) ---- */
typedef struct mg_cut_mill {
    size_t part, cut;
    bool millable;        /* max_deviation <= eps (nesting/access hold by construction) */
    bool nesting;         /* height field from the tool side: true for every MXG cut */
    double max_deviation; /* mm: Hausdorff distance of the removed region to its opening */
    mg_vec3 where;        /* world (assembled) point of the worst deviation */
    double radius;        /* tool radius tested */
} mg_cut_mill;

typedef struct mg_mill_report {
    mg_cut_mill *cuts;
    size_t ncuts;
    bool millable;        /* every cut millable */
    double eps;
} mg_mill_report;

/* Test every cut of the evaluated joint `a` against a bit of radius `radius` (NAN: the
 * radius of each cut in force). eps <= 0: MG_MILL_EPS_DEFAULT. */
mg_status mg_millability(const mg_eval *a, double radius, double eps, mg_mill_report *out,
                         mg_error *err);
void mg_mill_report_free(mg_mill_report *r);

/* ---- coupling ---- */
typedef struct mg_pair_metrics {
    size_t a, b;
    bool mating;              /* the design parts share an interface in this state */
    double overlap, gap;      /* slice-wise exact, mm^3 */
    double voxel_overlap, voxel_gap;
    mg_vec3 omega_lo, omega_hi; /* coupling box of the pair (empty: lo > hi) */
} mg_pair_metrics;

typedef struct mg_coupling_opts {
    double tau;        /* <= 0: MG_TAU_DEFAULT */
    int voxels;        /* <= 0: MG_VOXELS_DEFAULT */
    double margin;     /* Omega dilation in mm (0 allowed); NAN: 2 r + one voxel */
    int axis;          /* slice axis 1/2/3 = x/y/z; 0: chosen from the cut normals */
    int gauss;         /* Gauss-Legendre points per interval; <= 0: 5 */
    double max_step;   /* mm, longest integration interval; <= 0: extent / 32 */
    double flatten_tol;/* mm, chord error of arcs flattened in oblique sections; <= 0: 1e-3 */
    bool skip_exact;   /* voxel metrics only */
    int voxel_samples; /* k: every voxel is sampled at k^3 points (k^2 grid lines across it
                        * on a multi-jittered pattern, k points along each, staggered), so
                        * that it counts with its occupied fraction; 1 = the paper's
                        * cell-centre protocol; <= 0: MG_VOXEL_SAMPLES_DEFAULT; at most 8 */
    bool voxel_per_line; /* the voxel pass's reference path: every prism queried on every
                          * grid line (slow; the default path tabulates prisms on the grid
                          * and gives the same counts) */
} mg_coupling_opts;
/* tau MG_TAU_DEFAULT, voxels MG_VOXELS_DEFAULT, margin NAN (automatic), axis 0 (chosen),
 * gauss 5, max_step 0 (extent / 32), flatten_tol MG_EVAL_FLATTEN_TOL, voxel_samples
 * MG_VOXEL_SAMPLES_DEFAULT. Zero-initialised fields other than margin also mean their
 * default. */
mg_coupling_opts mg_coupling_opts_default(void);

typedef struct mg_coupling {
    mg_pair_metrics *pairs;
    size_t npairs;
    double overlap, gap, violation, deviation;             /* slice-wise exact */
    double voxel_overlap, voxel_gap, voxel_violation, voxel_deviation;
    double violation_area;    /* mm^2: lateral boundary area of the overlap and gap
                               * regions (slice perimeters integrated); the voxel counts can
                               * differ from the exact volumes by up to cell / 2 times it
                               * with cell centres (voxel_samples 1), about cell / (2 k^2)
                               * times it with k^3 samples */
    double tau;
    bool coupled;             /* violation < tau (slice-wise; voxel when skip_exact) */
    double voxel_cell;        /* mm */
    int grid[3];
    int voxel_samples;        /* k used: k^3 sample points per voxel (1: cell centres) */
    int axis;                 /* slice axis used (0/1/2 = x/y/z; -1: none) */
    size_t slices;            /* sections evaluated */
    mg_vec3 omega_lo, omega_hi; /* bounding box of Omega */
} mg_coupling;

/* Coupling metrics of the evaluated joint `a` against the design `design` (the same
 * joint's parts at r = 0 in the same state: built with mg_eval_new(j, 0, MG_CUTS_DESIGN, key, ...)).
 * Both must have the same parts. */
mg_status mg_coupling_compute(const mg_eval *a, const mg_eval *design,
                              const mg_coupling_opts *opt, mg_coupling *out, mg_error *err);
void mg_coupling_free(mg_coupling *c);

/* A method's model (a baseline, an optimised joint) evaluated with its cuts milled as
 * written (MG_CUTS_AS_WRITTEN) at radius r against the design (mg_eval_new(j, 0, MG_CUTS_DESIGN,
 * 0, ...)): millability (when mill) and the coupling metrics with the options co (NULL:
 * defaults). */
typedef struct mg_model_eval {
    bool millable, coupled;
    double overlap, gap, violation, deviation; /* slice-wise exact, mm^3 */
} mg_model_eval;
mg_status mg_evaluate_model(const mg_joint *model, const mg_eval *design, double r,
                            const mg_coupling_opts *co, bool mill, mg_model_eval *out, mg_error *err);

/* ---- baselines ---- */
typedef enum mg_method {
    MG_METHOD_DESIGN = 0, /* the file as written (MXG_r semantics) */
    MG_METHOD_MO,         /* every profile -> OPEN(profile, r) */
    MG_METHOD_ODF,        /* MO, then residuals flipped into the mating parts */
    MG_METHOD_DOGBONE,    /* disks on the bisector of every rounded convex corner */
    MG_METHOD_TBONE       /* disks pushed along the longer adjacent edge */
} mg_method;
const char *mg_method_name(mg_method m);
bool mg_method_parse(const char *s, mg_method *out);

/* Build the baseline joint model of `j` (taken as the MXG_0 design) at radius r (NAN:
 * the joint's tool radius; per-cut overrides apply). The result is a new joint whose
 * cuts are to be evaluated with MG_CUTS_AS_WRITTEN and whose tool radius is r (when given);
 * MG_METHOD_DESIGN returns a copy. */
mg_status mg_baseline(const mg_joint *j, mg_method m, double radius, mg_joint **out,
                      mg_error *err);
/* A deep copy of a joint. */
mg_joint *mg_joint_clone(const mg_joint *j);

/* ---- interlock (issue #16): which way can each part move? ----
 * At assembly state `key` (0 = assembled) of the design (r = 0, cuts as written), each
 * part in turn is translated alone by small steps s along a set of unit directions: the
 * 26 of the cube and, for every state, each part's displacement direction and its
 * reverse. The overlap volume of the moved part with every other part is integrated
 * exactly along rows parallel to the motion (spacing `cell`): on each row it is the
 * length of (I + s) n J for the moving part's intervals I and another part's J, so a
 * contact the step closes is measured along its full depth. A direction is free when
 * the overlap is <= tol at every step (free at the smallest step only is "play", e.g.
 * a socket longer than its tenon).
 *
 * Each part's allowed motion at the state is its path: the direction of its
 * displacement to the next state; for a part the next state leaves in place while all
 * its neighbours (the parts whose stock boxes come within the largest step of its own)
 * move by one common translation t, it is -t (the same relative motion).
 * A part locks when every free direction is its path, or the reverse of its path when
 * the rest of its path is one straight pull-out (a pin driven through, a tenon through
 * a through socket: held by friction or gravity, as the traditional joint is), unless
 * strict. A part with no path must have no free direction (a member held by a key).
 * So every part that is free at a state (all keys and pins of a keyed joint) must move
 * in the segment after it. A part free in every direction at a state after 0 has been
 * taken out: it is loose, and counts as locked. The joint locks when every part does. */
#define MG_INTERLOCK_MAX_STEPS 4

typedef struct mg_interlock_opts {
    double steps[MG_INTERLOCK_MAX_STEPS]; /* mm, increasing; default {0.5, 2} */
    size_t nsteps;  /* 1..MG_INTERLOCK_MAX_STEPS; 0: the default steps */
    double cell;    /* mm, row spacing; <= 0: 0.5 */
    double tol;     /* mm^3 counted as no overlap; <= 0: 0.05 */
    bool strict;    /* the reverse of a straight path is not tolerated */
    bool verdict_only; /* only the verdict (locks, locked, free) is wanted: a direction
                        * stops at the first row that blocks it (its overlaps are then
                        * lower bounds, `play` unset), and at state 0 the directions a
                        * part is allowed (which cannot unlock it) are not tried
                        * (`skipped`); the optimiser's lock test (docs/optimize.md) */
} mg_interlock_opts;
void mg_interlock_opts_default(mg_interlock_opts *o);

typedef struct mg_interlock_dir {
    mg_vec3 d;                               /* unit direction, world */
    double overlap[MG_INTERLOCK_MAX_STEPS];  /* mm^3 with all other parts, per step */
    size_t blocker;                          /* part with the largest overlap at the last step */
    bool free;                               /* overlap <= tol at every step */
    bool play;                               /* free at the first step only */
    bool path;                               /* d is the part's path */
    bool reverse;                            /* d is the reverse of its path */
    bool skipped;                            /* verdict_only: an allowed direction, not tried */
} mg_interlock_dir;

typedef struct mg_interlock_part {
    mg_interlock_dir *dirs;
    size_t ndirs, nfree;
    bool has_path;   /* the part (or, relatively, the rest) moves to the next state */
    mg_vec3 path;    /* unit direction of that motion (when has_path) */
    bool straight;   /* the rest of the path goes on along it */
    bool loose;      /* free in every direction at a state after 0 */
    bool locked;
} mg_interlock_part;

typedef struct mg_interlock_report {
    double key;
    mg_interlock_part *parts; /* one per joint part */
    size_t nparts;
    mg_interlock_opts opts;   /* in force */
    bool locks;
    size_t first_unlocked;    /* a part that does not lock (when !locks) */
} mg_interlock_report;

/* The interlock check of j's design at state `key` (0 or a state key); opt NULL:
 * defaults. MG_OK when the check ran, whatever its outcome (out->locks). */
mg_status mg_interlock_check(const mg_joint *j, double key, const mg_interlock_opts *opt,
                             mg_interlock_report *out, mg_error *err);
void mg_interlock_report_free(mg_interlock_report *r);


/* ==== Validation and assembly (src/analysis/validate.c, assembly.c) ==================
 * Validation of joint models at r = 0 and the assemblability check
 * (project issue #7). See docs/joints.md for the dataset and the definitions below.
 *
 * Everything is evaluated on the design (MXG_0: every cut removes its profile as
 * written, mg_eval_new(j, 0, MG_CUTS_DESIGN, key, ...)) with exact point / line membership.
 *
 * Validation (mg_validate_joint), on a regular grid of cubic cells over the bounding box
 * of all stocks (assembled) grown by one cell; a cell belongs to a part when its centre
 * does (membership is computed exactly along grid rows):
 *   - non-empty: every part has at least one cell;
 *   - connected: the part's cells form one 6-connected component;
 *   - overlap: for every pair of parts, the volume of their intersection, integrated
 *     exactly along grid rows (the length of A n B on each row times the cell area) in
 *     each of the three axis directions; the largest of the three estimates is reported
 *     (a thin overlap slab is seen exactly by the rows crossing it). Fails above
 *     overlap_tol (default 0.01 mm^3);
 *   - voids: the envelope E is the union of the parts' stocks; the joint region J is the
 *     set of points inside at least two stocks. An empty cell is a cell of E in no part.
 *     Empty cells 6-connected (through empty cells or cells outside E) to the outside of
 *     E are "open"; the others are enclosed voids. The validation fails when the enclosed
 *     void volume exceeds void_tol (default 1 mm^3). The open empty volume inside J is
 *     reported as `open_gap` (a clearance reaching the surface, e.g. a socket longer than
 *     its tenon) and fails validation only above open_gap_tol when that is > 0.
 *   - assembly: mg_assembly_check below.
 *
 * Assemblability (mg_assembly_check): each part follows the path through its placements
 * in state 0 and every assembly state in key order, interpolated linearly (translation
 * linearly, rotation along the geodesic) in steps such that no corner of any stock box
 * moves more than `step` (default 0.5 mm); all parts move together; the assembled state
 * itself is the first configuration tested. At every state (the assembled state and
 * each state key the path reaches) the overlap volume of every pair is integrated
 * slice-wise exactly (2D booleans on sections, as mg_coupling_compute), so that a sliver
 * thinner than the row spacing is measured too. At every step the
 * overlap volume of each pair whose placed stock boxes intersect is integrated exactly
 * along rows of spacing `cell` (default 1 mm) parallel to the dominant axis of the pair's
 * relative translation in that segment (the longest side of the boxes' intersection when
 * they do not move apart), so that an interference the motion creates is measured along
 * its depth from the first step; a state or step collides when some pair's overlap
 * exceeds `tol` (default 0.5 mm^3: the epsilon of "no overlap"). At the last state every pair of parts must be apart by `clearance`
 * (default 1 mm): their placed stock boxes are further apart than that, or else no grid
 * row (three axis directions, spacing `cell`) through the boxes' intersection grown by
 * the clearance finds the two parts closer than that along the row. A joint without
 * assembly states fails the check. */

/* ---- assemblability ---- */
typedef struct mg_assembly_opts {
    double step;      /* mm, largest corner displacement per step; <= 0: 0.5 */
    double cell;      /* mm, row spacing of the overlap integration; <= 0: 1 */
    double tol;       /* mm^3, overlap allowed at a step; <= 0: 0.5 */
    double clearance; /* mm, distance counted as "apart" at the last state; <= 0: 1 */
    mg_memo *memo;        /* the exact state tests' sections and pair intersections through
                           * this memo (eval.h; borrowed; NULL: none): the same results, bit
                           * for bit, shared with evaluations of the same model */
} mg_assembly_opts;
/* step 0.5 mm, cell 1 mm, tol 0.5 mm^3, clearance 1 mm, no memo. */
mg_assembly_opts mg_assembly_opts_default(void);

typedef struct mg_assembly_report {
    bool ok;              /* no collision and separated at the last state */
    bool has_states;      /* the joint has at least one assembly state */
    size_t steps;         /* configurations tested */
    bool collision;
    /* first collision (when collision): segment from state key `from_key` (0 = assembled)
     * to `to_key`, at `fraction` in (0, 1] of it; parts a < b; their overlap (mm^3) */
    double from_key, to_key, fraction;
    size_t a, b;
    double overlap;
    bool exact;           /* the collision was found by the exact integration at a state
                           * (else by the rows of a step) */
    double max_overlap;   /* largest pair overlap over the steps tested (mm^3) */
    bool separated;       /* at the last state every pair is apart */
    size_t sep_a, sep_b;  /* a pair still in contact (when !separated) */
    double sep_distance;  /* smallest row distance found for that pair (mm; 0 = touching) */
} mg_assembly_report;

mg_status mg_assembly_check(const mg_joint *j, const mg_assembly_opts *opt,
                            mg_assembly_report *out, mg_error *err);

/* Where the first collision of `r` is, as words for a message: "in the assembled state",
 * "at state K" or "at P% of the way from state A to B" (NUL-terminated, truncated to n). */
void mg_assembly_where(const mg_assembly_report *r, char *buf, size_t n);

/* ---- validation ---- */
typedef struct mg_validate_opts {
    double cell;          /* mm; <= 0: 0.5 */
    int max_cells;        /* cap on cells along the longest side; <= 0: 480 (and at most 2^25 cells) */
    double overlap_tol;   /* mm^3; <= 0: 0.01 */
    double void_tol;      /* mm^3; <= 0: 1 */
    double open_gap_tol;  /* mm^3; <= 0: open gaps are reported, never fail */
    bool skip_assembly;
    mg_assembly_opts assembly;
} mg_validate_opts;

#define MG_VALIDATE_MAX_PARTS 16

typedef struct mg_part_validation {
    double volume;        /* mm^3, cells x cell volume */
    size_t cells;
    size_t components;    /* 6-connected components */
    double stray;         /* mm^3 outside the largest component */
} mg_part_validation;

typedef struct mg_validation {
    size_t nparts;
    mg_part_validation parts[MG_VALIDATE_MAX_PARTS];
    double cell;
    int grid[3];
    bool nonempty, connected;
    double overlap;           /* largest pair overlap (mm^3) */
    size_t overlap_a, overlap_b;
    double total_overlap;     /* sum over pairs */
    bool overlap_ok;
    double envelope, joint_region; /* volumes of E and J (mm^3) */
    double void_volume;       /* enclosed empty volume (mm^3) */
    mg_vec3 void_where;       /* centre of one enclosed empty cell */
    double open_gap;          /* open empty volume inside J (mm^3) */
    mg_vec3 gap_where;
    bool voids_ok;
    mg_assembly_report assembly;
    bool assembly_checked;
    bool ok;
    char reason[256];         /* first failure in words ("" when ok) */
} mg_validation;

void mg_validate_opts_default(mg_validate_opts *o);
/* Validate the design of j (see above). Returns MG_OK when the checks could be run, even
 * if the joint fails them (out->ok); an error only for bad input or no memory. */
mg_status mg_validate_joint(const mg_joint *j, const mg_validate_opts *opt, mg_validation *out,
                            mg_error *err);

/* ---- dataset helpers ---- */
/* Distinct cut normals of a joint (unit vectors equal within 1e-6 are one direction). */
size_t mg_joint_directions(const mg_joint *j);
/* Total number of cuts. */
size_t mg_joint_cut_count(const mg_joint *j);
/* The .mxg files of a directory, sorted by name (malloc'd full paths). */
mg_status mg_list_joint_files(const char *dir, char ***paths, size_t *n, mg_error *err);
void mg_free_joint_files(char **paths, size_t n);

#ifdef __cplusplus
}
#endif
#endif
