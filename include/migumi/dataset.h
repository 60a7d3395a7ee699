/* migumi dataset — validation of joint models at r = 0 and the assemblability check
 * (project issue #7). See docs/joints.md for the dataset and the definitions below.
 *
 * Everything is evaluated on the design (MXG_0: every cut removes its profile as
 * written, mg_an_build(j, 0, MG_AN_EXACT, key)) with exact point / line membership.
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
 * itself is the first configuration tested. At every step the
 * overlap volume of each pair whose placed stock boxes intersect is integrated exactly
 * along rows of spacing `cell` (default 1 mm) parallel to the dominant axis of the pair's
 * relative translation in that segment (the longest side of the boxes' intersection when
 * they do not move apart), so that an interference the motion creates is measured along
 * its depth from the first step; a step collides when some pair's overlap exceeds `tol` (default
 * 0.5 mm^3). At the last state every pair of parts must be apart by `clearance`
 * (default 1 mm): their placed stock boxes are further apart than that, or else no grid
 * row (three axis directions, spacing `cell`) through the boxes' intersection grown by
 * the clearance finds the two parts closer than that along the row. A joint without
 * assembly states fails the check. */
#ifndef MIGUMI_DATASET_H
#define MIGUMI_DATASET_H

#include "migumi/common.h"
#include "migumi/mxg.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- assemblability ---- */
typedef struct mg_assembly_opts {
    double step;      /* mm, largest corner displacement per step; <= 0: 0.5 */
    double cell;      /* mm, row spacing of the overlap integration; <= 0: 1 */
    double tol;       /* mm^3, overlap allowed at a step; <= 0: 0.5 */
    double clearance; /* mm, distance counted as "apart" at the last state; <= 0: 1 */
} mg_assembly_opts;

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
    double max_overlap;   /* largest pair overlap over the steps tested (mm^3) */
    bool separated;       /* at the last state every pair is apart */
    size_t sep_a, sep_b;  /* a pair still in contact (when !separated) */
    double sep_distance;  /* smallest row distance found for that pair (mm; 0 = touching) */
} mg_assembly_report;

mg_status mg_assembly_check(const mg_joint *j, const mg_assembly_opts *opt,
                            mg_assembly_report *out, mg_error *err);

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
