/* migumi render — pictures of joints: shaded PNG renders and SVG slice drawings.
 *
 * Renders rasterise the part meshes (src/solid) on the CPU (OpenMP over image bands):
 * orthographic camera, one colour per part, Lambert + fill light, soft shadows from a
 * filtered shadow map onto the parts and a ground plane, screen-space ambient occlusion,
 * dark outlines on silhouettes and sharp edges, 2x2 supersampling. Output is
 * deterministic. Slices draw the planar cross-section of every part (see slice.c). */
#ifndef MIGUMI_RENDER_H
#define MIGUMI_RENDER_H

#include "migumi/common.h"
#include "migumi/solid.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum mg_view { MG_VIEW_ISO = 0, MG_VIEW_FRONT, MG_VIEW_TOP, MG_VIEW_SIDE } mg_view;
/* "iso", "front", "top", "side" -> view; false if unknown. */
bool mg_view_parse(const char *s, mg_view *out);

typedef struct mg_image {
    int w, h;
    unsigned char *rgb; /* w * h * 3, row-major, top row first */
} mg_image;
void mg_image_free(mg_image *im);
mg_status mg_image_write_png(const mg_image *im, const char *path, mg_error *err);

typedef struct mg_render_opts {
    mg_view view;
    int width, height;       /* default 960 x 720 */
    bool exploded;           /* separate the parts (mg_eval_explode_offsets) */
    double explode_scale;    /* default 1 */
    int supersample;         /* 1..4, default 2 */
    mg_mesh_opts mesh;       /* meshing of the parts (default: from the image size) */
} mg_render_opts;
/* Isometric view, 960 x 720, not exploded, scale 1, supersample 2, meshing from the size
 * (zero fields also mean these defaults). */
mg_render_opts mg_render_opts_default(void);

/* Part colour i (sRGB 0..1), cycling a fixed palette. */
void mg_part_color(size_t i, double rgb[3]);
/* Hex "#rrggbb" of part colour i into buf (8 bytes). */
void mg_part_color_hex(size_t i, char buf[8]);

/* Render the evaluated parts at their current placement. */
mg_status mg_render_eval(const mg_eval *s, const mg_render_opts *o, mg_image *out, mg_error *err);
/* Render given world-space meshes; colors[i] is the palette index of mesh i. */
mg_status mg_render_meshes(const mg_mesh *meshes, const size_t *colors, size_t n,
                           const mg_render_opts *o, mg_image *out, mg_error *err);

/* ---- slices ---- */
/* A place to flag in a slice drawing (e.g. where a cut is not millable). */
typedef struct mg_slice_marker {
    mg_vec3 world;           /* the point (world, state drawn); drawn at its projection */
    const char *label;       /* short caption, or NULL */
} mg_slice_marker;

typedef struct mg_slice_opts {
    mg_frame plane;          /* the section plane; drawing x = plane.u, y = plane.v */
    long cut_part, cut;      /* >= 0: the plane is that cut's plane (its profile drawn) */
    int samples;             /* marching-squares samples along the longer side; 0 = 480 */
    double width_px;         /* SVG width in px (0 = 900) */
    const char *title;       /* optional caption */
    bool focus;              /* with a named cut: frame the drawing around its profile */
    /* A baseline drawn instead of the naive MXG_r (`now` built from the method's model
     * with its cuts as written): its name for the legend, and the bit radius for the
     * legend and the mill paths (of the method's profiles). NULL: MXG_r as before. */
    const char *method;
    double method_radius;
    const mg_slice_marker *markers; /* drawn as red crosses with their labels */
    size_t nmarkers;
} mg_slice_opts;
/* No named cut (cut_part = cut = -1), 480 samples, 900 px, no title, no method. */
mg_slice_opts mg_slice_opts_default(void);

/* SVG of the section of `now` (parts at the current radius) in the plane: parts filled
 * per colour; for every cut whose plane is parallel to the section and whose removed
 * volume reaches it: the design profile (r = 0) dashed, the opened profile solid and
 * the mill path (bit centre) dotted; overlaps of two parts hatched red; gaps (inside
 * the union of the `design` parts but in no part of `now`) hatched blue; a scale bar
 * and a legend. */
mg_status mg_slice_svg(const mg_eval *now, const mg_eval *design, const mg_slice_opts *o,
                       mg_buf *out, mg_error *err);
/* Statistics of the last slice (areas in mm^2 from the sampling). */
typedef struct mg_slice_stats {
    double part_area[16];
    double overlap_area, gap_area;
} mg_slice_stats;
mg_status mg_slice_svg_stats(const mg_eval *now, const mg_eval *design, const mg_slice_opts *o,
                             mg_buf *out, mg_slice_stats *stats, mg_error *err);

#ifdef __cplusplus
}
#endif
#endif
