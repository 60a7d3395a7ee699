/* migumi cam — from an evaluated joint to the machine: tools, setups, toolpaths,
 * G-code posts (GRBL, LinuxCNC, OpenSBP), setup sheets and DXF/SVG exports (issue #12).
 * See docs/cam.md for the conventions (work zero, machine frame, the G-code subset).
 *
 * Machine frame of a setup: a machine point (x, y, z) is the part-frame point
 * origin + x u + y v + z n, with n the tool direction (out of the stock, toward the
 * spindle), (u, v, n) right-handed, z = 0 on the work zero (by default the stock's top
 * face along n) and (x, y) = (0, 0) on the corner of the stock's rectangle (its
 * projection's bounding box) with the smallest x and y. Every length is in mm. */
#ifndef MIGUMI_CAM_H
#define MIGUMI_CAM_H

#include "migumi/common.h"
#include "migumi/eval.h"
#include "migumi/geom2.h"
#include "migumi/mxg.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- tool (src/cam/tool.c) ---- */
typedef struct mg_cam_tool {
    char name[64];
    double diameter;         /* cutting diameter = 2 r */
    double flute_length;     /* cutting length: the deepest cut, measured from the material top */
    double shank_diameter;
    double stickout;         /* collet face to tip; a cut deeper than this would bury the collet */
    int flutes;
    double rpm;              /* spindle speed, 1/min */
    double feed;             /* cutting feed, mm/min */
    double plunge_feed;      /* vertical and ramp feed, mm/min */
    double stepdown;         /* largest depth per pass, mm */
    double stepover;         /* largest radial step as a fraction of the diameter, (0, 1] */
    double finish_allowance; /* radial stock left by the roughing rings for the finish pass, mm */
} mg_cam_tool;

/* The built-in 1/4" (6.35 mm) two-flute up-cut spiral (preset "upcut-1/4"). */
mg_cam_tool mg_cam_tool_default(void);
/* Preset by name: "upcut-1/4" (alias "1/4"), "upcut-1/4-long" (2" cutting length),
 * "upcut-1/8" (alias "1/8"). */
mg_status mg_cam_tool_preset(const char *name, mg_cam_tool *out, mg_error *err);
/* Apply "key=value,key=value,..." (keys as the JSON tool file; "preset=NAME" first
 * replaces the whole tool, "radius=R" sets the diameter to 2R). */
mg_status mg_cam_tool_set(mg_cam_tool *t, const char *kv, mg_error *err);
/* Apply a JSON tool file's object ({"preset": ..., "diameter": ..., ...}); unknown keys
 * are errors. `file` names it in messages. */
mg_status mg_cam_tool_parse_json(mg_cam_tool *t, const char *text, size_t len, const char *file,
                                 mg_error *err);
mg_status mg_cam_tool_load(mg_cam_tool *t, const char *path, mg_error *err);
/* Every field finite and in range (names the field). */
mg_status mg_cam_tool_check(const mg_cam_tool *t, mg_error *err);

/* ---- options ---- */
typedef enum mg_cam_post { MG_POST_GRBL = 0, MG_POST_LINUXCNC, MG_POST_OPENSBP } mg_cam_post;
bool mg_cam_post_parse(const char *s, mg_cam_post *out);
const char *mg_cam_post_name(mg_cam_post p);
const char *mg_cam_post_ext(mg_cam_post p); /* "nc" (GRBL, LinuxCNC) or "sbp" */

#define MG_CAM_FLAT_ARC_SAGITTA 5e-4 /* mm: an arc deviating less from its chord is a line */

typedef struct mg_cam_opts {
    mg_cam_tool tool;
    mg_cam_post post;
    bool conventional;       /* false: climb (removed region on the left of every loop) */
    double safe_height;      /* mm above the work zero for rapids between regions (5) */
    double clearance;        /* mm above a cleared level for rapids down (1) */
    double through_allowance;/* mm a through-cut goes past the far face (0.5) */
    double ramp_angle;       /* degrees of the ramp/helix entry (3) */
    int max_ramp_laps;       /* laps of a ramp on a small loop before it steepens (20) */
    double rapid_rate;       /* mm/min assumed for G0 in time estimates (5000) */
    double key;              /* assembly state whose placement is reported (0) */
    long part;               /* only this part index (-1: all) */
    bool pictures;           /* mg_cam_write_dir renders DIR/<stem>.png per setup (true) */
} mg_cam_opts;
mg_cam_opts mg_cam_opts_default(void);

/* ---- toolpaths (src/cam/path.c) ---- */
typedef enum mg_cam_move_kind { MG_MOVE_RAPID = 0, MG_MOVE_LINE, MG_MOVE_ARC } mg_cam_move_kind;
typedef struct mg_cam_move {
    mg_cam_move_kind kind;
    mg_vec3 p;      /* end point, machine frame */
    mg_vec2 c;      /* arc centre (machine x, y) */
    bool ccw;       /* arc direction seen from +z (G3) */
    double feed;    /* mm/min (0 for rapids) */
} mg_cam_move;

typedef struct mg_cam_path {
    mg_cam_move *m;
    size_t n, cap;
    mg_vec3 start;  /* where the first move starts */
    bool failed;    /* an allocation failed */
} mg_cam_path;
void mg_cam_path_free(mg_cam_path *p);

/* The region the bit centre may sweep to mill `removed` (the cut's shape in the setup
 * plane) out of a stock whose projection is `stock`: with F = removed ∪ (air around
 * the stock), the centres are erode(F, r) ∩ dilate(removed ∩ stock, r). Its boundary
 * is the finish pass (the mill path). */
mg_status mg_cam_centre_region(const mg_shape *removed, const mg_shape *stock, double r,
                               mg_shape *out, mg_error *err);

/* Statistics of one generated region. */
typedef struct mg_cam_stats {
    int levels, rings;
    double cut_length, rapid_length; /* mm */
    double time_s;                   /* estimated, feeds and opts->rapid_rate */
} mg_cam_stats;

/* Append the toolpath that clears the centre region K (mg_cam_centre_region) from the
 * material top ztop down to zfloor (< ztop; machine z): levels at most tool.stepdown
 * apart with the last exactly at zfloor; at each level the rings offset(K, -a - j s)
 * (a = finish allowance, s = stepover * diameter, innermost first), then ∂K (the
 * finish pass; all levels after the roughing when a > 0). Entry into every loop by a
 * ramp along it from the level above; links at level only when they stay inside K;
 * otherwise a retract to opts->safe_height. The path ends at safe height. */
mg_status mg_cam_pocket(const mg_shape *K, double ztop, double zfloor, const mg_cam_opts *o,
                        mg_cam_path *path, mg_cam_stats *stats, mg_error *err);
/* Length-based time of a path (feeds; rapids at rapid_rate). */
double mg_cam_path_time(const mg_cam_path *p, double rapid_rate, double *cut_len, double *rapid_len);

/* ---- posts (src/cam/post.c) ---- */
/* The (migumi-setup ...) header line's data. */
typedef struct mg_cam_frame_info {
    const char *part;
    int setup;               /* 1-based */
    mg_frame frame;          /* origin, u, v, n of the machine frame in the part frame */
    double radius;
} mg_cam_frame_info;
/* Write a program: header comments (the lines of `comments`, one per line, no
 * parentheses inside), the migumi-setup line, the preamble, the path, the end. */
mg_status mg_cam_post_write(mg_cam_post post, const mg_cam_frame_info *fi, const char *const *comments,
                            size_t ncomments, const mg_cam_tool *tool, const mg_cam_path *path,
                            double safe_height, mg_buf *out, mg_error *err);

/* ---- exports (src/cam/export.c) ---- */
/* DXF R12 (LINE and ARC entities) of named layers of shapes. */
typedef struct mg_cam_layer {
    const char *name;
    const mg_shape *shape;
    const char *color;       /* SVG stroke colour */
    int aci;                 /* DXF colour index */
} mg_cam_layer;
void mg_cam_dxf(const mg_cam_layer *layers, size_t n, mg_buf *out);
/* SVG in millimetres (width/height in mm, viewBox in mm, y up as in the machine). */
void mg_cam_svg(const mg_cam_layer *layers, size_t n, const char *title, mg_buf *out);

/* ---- setups and jobs (src/cam/setup.c, src/cam/job.c) ---- */
typedef struct mg_cam_cut {
    size_t cut;              /* index in the part's cuts */
    const char *name;
    double zfloor;           /* machine z of the floor (through-cuts: past the far face) */
    double ztop;             /* machine z of the material top (0 in the default zero) */
    double radius;           /* the cut's radius in force */
    bool through;
    mg_shape removed;        /* the cut's shape in the setup plane (machine x, y) */
    mg_shape centres;        /* K: the bit centre's region; ∂K = the mill path */
    mg_cam_path path;
    mg_cam_stats stats;
} mg_cam_cut;

typedef struct mg_cam_setup {
    size_t part;
    int number;              /* 1-based, in milling order */
    mg_frame frame;          /* machine frame in the part's frame */
    char direction[32];      /* "+z", "-x", "n0.707_0_0.707" ... for the file name */
    char orientation[512];   /* face up / jig tilt, rotation on the bed, in words */
    char zero[256];           /* the work zero, in words */
    bool oblique, upright, on_milled_face;
    mg_shape stock;          /* the stock's projection (machine x, y) */
    double zbot;             /* machine z of the stock's far face */
    mg_cam_cut *cuts;
    size_t ncuts;
    mg_cam_path path;        /* all cuts of the setup, in order */
    double time_s;
} mg_cam_setup;

typedef struct mg_cam_job {
    const mg_eval *eval;
    mg_cam_opts opts;
    mg_cam_setup *setups;    /* grouped by part, in milling order */
    size_t nsetups;
    mg_warnings warnings;
} mg_cam_job;

/* Build every setup and toolpath of the evaluated joint e (its cuts in MG_CUTS_OPENED
 * or MG_CUTS_AS_WRITTEN mode). Fails naming part and cut on a cut deeper than the
 * flute length or the stick-out. Progress (optional): called once per setup. */
typedef void (*mg_cam_progress)(void *ctx, size_t done, size_t total);
mg_status mg_cam_build(const mg_eval *e, const mg_cam_opts *o, mg_cam_progress progress, void *ctx,
                       mg_cam_job *out, mg_error *err);
void mg_cam_job_free(mg_cam_job *j);

/* The program of setup s (the chosen post). */
mg_status mg_cam_setup_program(const mg_cam_job *j, const mg_cam_setup *s, mg_buf *out, mg_error *err);
/* The setup sheet in Markdown or HTML. */
void mg_cam_sheet_md(const mg_cam_job *j, mg_buf *out);
void mg_cam_sheet_html(const mg_cam_job *j, mg_buf *out);
/* Pictures (src/cam/picture.c): the part's mesh (world coordinates of the state
 * placed), then per setup a render in the setup's orientation, machine +Z up, with the
 * work zero (a cube) and the tool direction (a post on it) marked. */
struct mg_mesh;
struct mg_image;
mg_status mg_cam_part_mesh(const mg_cam_job *j, size_t part, struct mg_mesh *out, mg_error *err);
mg_status mg_cam_setup_picture(const mg_cam_job *j, const mg_cam_setup *s, const struct mg_mesh *part_mesh,
                               int width, struct mg_image *out, mg_error *err);
/* File stem of a setup: "<part>-<k>-<direction>". */
void mg_cam_setup_stem(const mg_cam_job *j, const mg_cam_setup *s, char *buf, size_t cap);
/* Write DIR/<stem>.nc per setup, DIR/<stem>.svg (the plan from the tool) and with
 * opts.pictures DIR/<stem>.png, DIR/setups.md, DIR/setups.html and per cut
 * DIR/<stem>-<cut>.dxf and .svg (the directory must exist). */
mg_status mg_cam_write_dir(const mg_cam_job *j, const char *dir, mg_error *err);

#ifdef __cplusplus
}
#endif
#endif
