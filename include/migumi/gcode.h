/* migumi gcode — a G-code reader and a tri-dexel cutting simulation.
 *
 * The reader takes G-code TEXT (any CAM program's, migumi's own included) in the RS274
 * subset that GRBL and LinuxCNC share and returns the moves it commands: lines and arcs
 * in machine coordinates (mm), each with its feed, rapid flag and source line. It shares
 * nothing with the toolpath generator: it is the independent check on it.
 *
 * The simulation sweeps a flat-end cylinder of the tool's radius (unbounded toward the
 * tool side, +Z of the machine) along every move through a tri-dexel model of the stock:
 * three grids of rays along the part frame's X, Y and Z, one ray per cell centre, each
 * holding the exact intervals of material left along it. Each move's swept volume is
 * intersected with a ray exactly (lines in any orientation; arcs in the plane across the
 * tool exactly for rays along or across the tool; other arcs as chords with a sagitta of
 * at most MG_SIM_CHORD_SAG). See docs/simulate.md for formats, cost and accuracy.
 *
 * No printing, no global state; results are deterministic whatever the thread count. */
#ifndef MIGUMI_GCODE_H
#define MIGUMI_GCODE_H

#include "migumi/common.h"
#include "migumi/geom2.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- reader (src/gcode/reader.c) ---- */

typedef enum mg_gc_plane { MG_GC_XY = 0, MG_GC_ZX = 1, MG_GC_YZ = 2 } mg_gc_plane; /* G17 G18 G19 */

typedef struct mg_gc_move {
    bool arc;          /* G2/G3 (else a straight G0/G1) */
    bool rapid;        /* G0 */
    mg_vec3 a, b;      /* start and end, machine coordinates in mm */
    /* arcs: centre (at the start's level along the plane's normal), radius, start angle
     * and signed sweep (rad, counter-clockwise positive in the plane's (first, second)
     * axes: (X, Y), (Z, X), (Y, Z)); the normal coordinate varies linearly (helix). */
    mg_gc_plane plane;
    mg_vec3 c;
    double radius, a0, sweep;
    double feed;       /* mm/min (0 for rapids) */
    double spindle;    /* rpm commanded (0 when M5 / never on) */
    int tool;          /* T in force (0 = none given) */
    int line;          /* source line (1-based) */
} mg_gc_move;

/* The setup a file is milled in: machine point (x, y, z) lies at origin + x u + y v + z n
 * in its part's assembled frame (n = u x v is the tool side). Optional tool data: NAN
 * when absent. */
typedef struct mg_gc_setup {
    char part[128];    /* part name ("" = not given) */
    char name[64];     /* setup label ("" = not given) */
    mg_vec3 origin, u, v, n;
    double tool_radius, flute, plunge_feed;
} mg_gc_setup;

typedef struct mg_gcode {
    char *filename;
    mg_gc_move *moves;
    size_t nmoves, cap;
    bool have_setup;   /* a (migumi-setup ...) header comment was read */
    mg_gc_setup setup;
    bool inch;         /* G20 was in force at some point */
    double dwell_s;    /* total G4 dwell, seconds */
    int nlines;
} mg_gcode;

typedef struct mg_gcode_opts {
    bool lenient;      /* unsupported words and codes warn and are ignored (default: error) */
} mg_gcode_opts;
mg_gcode_opts mg_gcode_opts_default(void);

/* Arc check (GRBL's rule, error 33): the distances of the start and the end from the
 * centre differ by more than MG_GC_ARC_TOL mm and by more than MG_GC_ARC_TOL_BIG mm or
 * MG_GC_ARC_TOL_REL of the radius. */
#define MG_GC_ARC_TOL 0.005
#define MG_GC_ARC_TOL_BIG 0.5
#define MG_GC_ARC_TOL_REL 0.001
#define MG_GC_MAX_COORD 1.0e5   /* mm: larger coordinates are errors */
#define MG_GC_MAX_LINE 4096     /* characters per line */

/* Parse text; warnings (lenient skips, G54, ...) are "FILE:LINE:COL: warning: ..." lines
 * added to w (may be NULL). Errors: MG_ERR_INPUT with file, line and column. */
mg_status mg_gcode_parse(const char *text, size_t len, const char *filename, const mg_gcode_opts *o,
                         mg_gcode **out, mg_warnings *w, mg_error *err);
mg_status mg_gcode_load(const char *path, const mg_gcode_opts *o, mg_gcode **out, mg_warnings *w,
                        mg_error *err);
void mg_gcode_free(mg_gcode *g);

/* Parse the body of a setup comment ("part=A setup=1 origin=0,0,30 u=1,0,0 v=0,1,0
 * n=0,0,1 r=3.175 flute=25 plunge=300"); file/line/col locate it for errors. */
mg_status mg_gc_setup_parse(const char *text, const char *file, int line, int col, mg_gc_setup *out,
                            mg_error *err);
/* The identity setup (machine = part frame), no part, no tool data. */
mg_gc_setup mg_gc_setup_identity(void);
/* Machine point -> part frame; part-frame point / direction -> machine. */
mg_vec3 mg_gc_setup_to_part(const mg_gc_setup *s, mg_vec3 m);
mg_vec3 mg_gc_setup_to_machine(const mg_gc_setup *s, mg_vec3 p);
mg_vec3 mg_gc_setup_dir_to_machine(const mg_gc_setup *s, mg_vec3 d);

/* Point of a move at parameter f in [0, 1]; path length (helix length for arcs). */
mg_vec3 mg_gc_move_point(const mg_gc_move *m, double f);
double mg_gc_move_length(const mg_gc_move *m);

/* ---- simulation (src/gcode/sim.c, sweep.c) ---- */

#define MG_SIM_CHORD_SAG 1e-3 /* mm: chord sagitta for arcs not solved in closed form */

/* The stock's intervals along the part-frame line p0 + t d (d a unit axis), clipped to
 * [t0, t1]: the simulation starts from these. */
typedef mg_status (*mg_sim_stock_fn)(void *ctx, mg_vec3 p0, mg_vec3 d, double t0, double t1,
                                     mg_ivals *out, mg_error *err);

typedef struct mg_sim_opts {
    double resolution;   /* mm, dexel spacing (default 0.1) */
    double tool_radius;  /* mm (required, > 0) */
    double flute;        /* mm, cutting length (NAN: not checked) */
    double plunge_feed;  /* mm/min, fastest allowed feed along the tool into material (NAN: not checked) */
    double rapid_rate;   /* mm/min for time estimates (default 5000) */
    int threads;         /* OpenMP threads (0 = the runtime's default) */
} mg_sim_opts;
mg_sim_opts mg_sim_opts_default(void);

/* Dexel counts are limited so that a typo in --resolution cannot exhaust memory. */
#define MG_SIM_MAX_RAYS 40000000

typedef struct mg_sim mg_sim;

/* A simulation over the part-frame box [lo, hi] whose material starts as stock(). */
mg_status mg_sim_new(mg_vec3 lo, mg_vec3 hi, const mg_sim_opts *o, mg_sim_stock_fn stock,
                     void *ctx, mg_sim **out, mg_error *err);
void mg_sim_free(mg_sim *s);

/* What one program did (accumulated over mg_sim_run calls when the same report is
 * passed again). Problems name the first offending source line and a part-frame point. */
typedef struct mg_sim_issue {
    size_t count;        /* moves with this problem */
    char file[256];
    int line;            /* first one */
    mg_vec3 at;          /* part frame */
    double amount;       /* rapids: material length hit (mm); plunges: axial feed (mm/min);
                          * flute: depth below the stock top (mm) */
} mg_sim_issue;

typedef struct mg_sim_report {
    size_t moves, feed_moves, rapid_moves, arcs;
    size_t dexel_moves;  /* ray-move pairs solved */
    double feed_length, rapid_length; /* mm */
    double time_s;       /* machining time estimate: feeds, rapids at rapid_rate, dwells */
    mg_sim_issue rapid_in_material, fast_plunge, too_deep, spindle_off;
} mg_sim_report;

/* Sweep the tool along every move of g, placed by setup (machine -> part frame), in
 * order. The setup's tool radius, flute length and plunge feed, where given, override
 * the options'. The flute check measures depth below the top of the simulation box
 * along the tool. */
mg_status mg_sim_run(mg_sim *s, const mg_gcode *g, const mg_gc_setup *setup, mg_sim_report *rep,
                     mg_error *err);

/* Volume of the material left (mm^3), from the three dexel grids with sub-cell wall
 * positions (see docs/simulate.md); the stock volume as sampled at creation. */
double mg_sim_volume(const mg_sim *s);
double mg_sim_stock_volume(const mg_sim *s);
/* Grid: cells per axis and spacing. */
void mg_sim_grid(const mg_sim *s, int n[3], double h[3], mg_vec3 *lo);

/* Comparison with a model sampled on the same grid (a second mg_sim made with the same
 * box and resolution whose "stock" is the model part: exact intervals of the model along
 * each ray). Gouge: material removed that the model keeps; leftover: material left that
 * the model removes. Depths are dist(ctx, p), the distance of a part-frame point from the
 * model's surface, at the ends and middle of each differing ray interval (dist NULL: the
 * interval's length). Differences shorter than 1e-4 mm along a ray are ignored. */
typedef double (*mg_sim_dist_fn)(void *ctx, mg_vec3 p);
typedef struct mg_sim_compare {
    double model_volume, sim_volume;
    double gouge_volume, leftover_volume; /* mm^3 */
    double max_gouge, max_leftover;       /* mm */
    mg_vec3 gouge_at, leftover_at;        /* part frame */
} mg_sim_compare;
mg_status mg_sim_compare_model(const mg_sim *sim, const mg_sim *model, mg_sim_dist_fn dist, void *ctx,
                               mg_sim_compare *out, mg_error *err);

/* Intervals of material left along ray (axis k, cell i, j) (for tests and pictures). */
size_t mg_sim_ray(const mg_sim *s, int k, int i, int j, const double **iv);

/* ---- a part of a joint (src/gcode/verify.c) ---- */
struct mg_eval_part;
struct mg_mesh;

typedef struct mg_sim_verdict {
    double tool_radius;      /* of the last program */
    double stock_volume, removed_volume, volume_error; /* error: (sim - model) / model */
    mg_sim_report rep;
    mg_sim_compare cmp;
} mg_sim_verdict;

/* Simulate programs files[0..n) in order on the stock of part p (assembled frame), or on
 * `stock` (a box or cylinder in the part's frame) when non-NULL, and compare with p itself
 * as evaluated; setups[i] places files[i]. The simulation and the model's dexels are
 * returned in *sim and *model when those are non-NULL. */
struct mg_stock;
mg_status mg_simulate_part(const struct mg_eval_part *p, const struct mg_stock *stock, mg_gcode *const *files,
                           const mg_gc_setup *setups, size_t n, const mg_sim_opts *o, mg_sim_verdict *out,
                           mg_sim **sim, mg_sim **model, mg_error *err);
/* Parse --stock: "box=X0,Y0,Z0,X1,Y1,Z1" or "cylinder=BX,BY,BZ,AX,AY,AZ,RADIUS,LENGTH". */
mg_status mg_sim_stock_parse(const char *spec, struct mg_stock *out, mg_error *err);
/* Whether a verdict passes: deviations within tol (mm), no rapid through material, no
 * fast plunge, nothing deeper than the flute. */
bool mg_sim_verdict_ok(const mg_sim_verdict *v, double tol);

/* ---- outputs (src/gcode/sim_out.c) ---- */
/* A closed, consistently oriented triangle mesh of the material left, from the Z dexels
 * (columns of the cell's cross-section between exact interval ends). */
mg_status mg_sim_mesh(const mg_sim *s, struct mg_mesh *out, mg_error *err);
/* Three orthographic views (along X, Y and Z of the part frame) of the simulated part,
 * shaded by depth, with gouges deeper than tol red and leftovers blue; written as PNG. */
mg_status mg_sim_diff_png(const mg_sim *sim, const mg_sim *model, double tol, const char *path, mg_error *err);

#ifdef __cplusplus
}
#endif
#endif
