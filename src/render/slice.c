/* Slice drawings: the planar section of every part as an SVG.
 *
 * Part sections, overlaps and gaps are contoured with marching squares on the parts'
 * distance bounds sampled in the plane (exact sign, linear interpolation of the exact
 * distance on sample edges). Where the plane is parallel to a cut's plane the cut's 2D
 * profiles come straight from geom2 and are drawn exactly (lines and circular arcs): the
 * design profile, its opening at the bit radius and the mill path (bit centre). */
#include "migumi/render.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static inline mg_vec3 v3(double x, double y, double z) { return (mg_vec3){x, y, z}; }
static inline double vdot(mg_vec3 a, mg_vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
static inline mg_vec3 vsub(mg_vec3 a, mg_vec3 b) { return v3(a.x - b.x, a.y - b.y, a.z - b.z); }

typedef struct field {
    size_t nx, ny;
    double x0, y0, h;
    float *v;
} field;

typedef struct svgmap { double x0, y1, s, pad; } svgmap;
static double SX(const svgmap *m, double x) { return (x - m->x0) * m->s + m->pad; }
static double SY(const svgmap *m, double y) { return (m->y1 - y) * m->s + m->pad; }

/* Marching squares: contour loops of {v < 0} as one SVG path "d"; returns the area. */
static double contour_path(const field *f, const svgmap *sm, mg_buf *b)
{
    size_t nx = f->nx, ny = f->ny;
    size_t ne = 2 * nx * ny;
    long *next = malloc(ne * sizeof *next);
    bool *seen = calloc(ne, 1);
    if (!next || !seen) {
        free(next);
        free(seen);
        b->failed = true;
        return 0;
    }
    for (size_t e = 0; e < ne; e++)
        next[e] = -1;
    /* edge ids: H(i,j) = 2*(j*nx+i) from (i,j) to (i+1,j); V(i,j) = 2*(j*nx+i)+1 to (i,j+1) */
    for (size_t j = 0; j + 1 < ny; j++)
        for (size_t i = 0; i + 1 < nx; i++) {
            size_t c[4] = {j * nx + i, j * nx + i + 1, (j + 1) * nx + i + 1, (j + 1) * nx + i};
            long eid[4] = {(long)(2 * (j * nx + i)), (long)(2 * (j * nx + i + 1) + 1),
                           (long)(2 * ((j + 1) * nx + i)), (long)(2 * (j * nx + i) + 1)};
            bool in[4];
            int nin = 0;
            for (int k = 0; k < 4; k++) {
                in[k] = f->v[c[k]] < 0;
                nin += in[k];
            }
            if (nin == 0 || nin == 4)
                continue;
            long ce[4];
            int ent[4], m = 0;
            for (int k = 0; k < 4; k++)
                if (in[k] != in[(k + 1) % 4]) {
                    ce[m] = eid[k];
                    ent[m] = !in[k] && in[(k + 1) % 4];
                    m++;
                }
            bool join = m == 4 && (f->v[c[0]] + f->v[c[1]] + f->v[c[2]] + f->v[c[3]]) < 0;
            for (int q = 0; q < m; q++)
                if (ent[q])
                    next[ce[q]] = ce[join ? (q + m - 1) % m : (q + 1) % m];
        }
    double area2 = 0;
    for (size_t e0 = 0; e0 < ne; e0++) {
        if (next[e0] < 0 || seen[e0])
            continue;
        size_t e = e0;
        bool first = true;
        double px0 = 0, py0 = 0, lx = 0, ly = 0;
        while (!seen[e] && next[e] >= 0) {
            seen[e] = true;
            size_t p = e / 2;
            size_t i = p % nx, j = p / nx;
            size_t q = (e & 1) ? p + nx : p + 1;
            double a = f->v[p], bb = f->v[q];
            double t = a / (a - bb);
            if (!(t >= 0 && t <= 1))
                t = 0.5;
            double x = f->x0 + f->h * ((double)i + ((e & 1) ? 0 : t));
            double y = f->y0 + f->h * ((double)j + ((e & 1) ? t : 0));
            if (first) {
                mg_buf_printf(b, "M%.2f %.2f", SX(sm, x), SY(sm, y));
                px0 = x;
                py0 = y;
                first = false;
            } else {
                mg_buf_printf(b, "L%.2f %.2f", SX(sm, x), SY(sm, y));
                area2 += lx * y - ly * x;
            }
            lx = x;
            ly = y;
            e = (size_t)next[e];
        }
        area2 += lx * py0 - ly * px0;
        mg_buf_printf(b, "Z");
    }
    free(next);
    free(seen);
    return fabs(area2) * 0.5; /* loops are consistently oriented: |sum| is the area */
}

/* a loop in cut-frame coordinates mapped to the section plane */
static void loop_path(const mg_loop *l, const mg_eval_part *p, const mg_frame *cf, const mg_frame *pl,
                      const svgmap *sm, mg_buf *b)
{
    if (l->n == 0)
        return;
    /* in-plane mapping: world = place(o + a u + b v); reflection flips bulges */
    mg_vec3 o = mg_xform_apply(&p->place, cf->origin);
    mg_vec3 U = vsub(mg_xform_apply(&p->place, v3(cf->origin.x + cf->u.x, cf->origin.y + cf->u.y, cf->origin.z + cf->u.z)), o);
    mg_vec3 V = vsub(mg_xform_apply(&p->place, v3(cf->origin.x + cf->v.x, cf->origin.y + cf->v.y, cf->origin.z + cf->v.z)), o);
    double a11 = vdot(U, pl->u), a12 = vdot(V, pl->u), a21 = vdot(U, pl->v), a22 = vdot(V, pl->v);
    double tx = vdot(vsub(o, pl->origin), pl->u), ty = vdot(vsub(o, pl->origin), pl->v);
    double det = a11 * a22 - a12 * a21;
    for (size_t i = 0; i <= l->n; i++) {
        const mg_vertex *w = &l->v[i % l->n];
        double x = tx + a11 * w->x + a12 * w->y, y = ty + a21 * w->x + a22 * w->y;
        if (i == 0) {
            mg_buf_printf(b, "M%.3f %.3f", SX(sm, x), SY(sm, y));
            continue;
        }
        const mg_vertex *pv = &l->v[i - 1];
        double bulge = det < 0 ? -pv->bulge : pv->bulge;
        if (bulge == 0) {
            mg_buf_printf(b, "L%.3f %.3f", SX(sm, x), SY(sm, y));
        } else {
            double px = tx + a11 * pv->x + a12 * pv->y, py = ty + a21 * pv->x + a22 * pv->y;
            double chord = hypot(x - px, y - py);
            double th = 4 * atan(fabs(bulge));
            double r = chord / (2 * sin(th / 2)) * sm->s;
            mg_buf_printf(b, "A%.3f %.3f 0 %d %d %.3f %.3f", r, r, th > MG_PI ? 1 : 0, bulge > 0 ? 0 : 1,
                          SX(sm, x), SY(sm, y));
        }
    }
    mg_buf_printf(b, "Z");
}

static void shape_path(const mg_shape *s, const mg_eval_part *p, const mg_frame *cf, const mg_frame *pl,
                       const svgmap *sm, mg_buf *b)
{
    for (size_t l = 0; l < s->n; l++)
        loop_path(&s->loops[l], p, cf, pl, sm, b);
}

static double nice_len(double target)
{
    double e = pow(10, floor(log10(target)));
    double m = target / e;
    return (m >= 5 ? 5 : m >= 2 ? 2 : 1) * e;
}

static void xml_text(mg_buf *b, const char *s)
{
    for (; s && *s; s++) {
        if (*s == '<')
            mg_buf_printf(b, "&lt;");
        else if (*s == '>')
            mg_buf_printf(b, "&gt;");
        else if (*s == '&')
            mg_buf_printf(b, "&amp;");
        else
            mg_buf_append(b, s, 1);
    }
}

mg_status mg_slice_svg_stats(const mg_eval *now, const mg_eval *design, const mg_slice_opts *o,
                             mg_buf *out, mg_slice_stats *stats, mg_error *err)
{
    const mg_frame *pl = &o->plane;
    size_t np = now->nparts;
    if (design && design->nparts != np)
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "slice: design and milled joints differ");
    /* extent: parts whose box meets the plane */
    double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
    bool *hit = calloc(np ? np : 1, sizeof *hit);
    if (!hit)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    for (size_t i = 0; i < np; i++) {
        const mg_eval_part *p = &now->parts[i];
        double zmin = INFINITY, zmax = -INFINITY;
        double ax0 = INFINITY, ax1 = -INFINITY, ay0 = INFINITY, ay1 = -INFINITY;
        for (int k = 0; k < 8; k++) {
            mg_vec3 c = v3((k & 1) ? p->hi.x : p->lo.x, (k & 2) ? p->hi.y : p->lo.y, (k & 4) ? p->hi.z : p->lo.z);
            mg_vec3 w = vsub(mg_xform_apply(&p->place, c), pl->origin);
            double z = vdot(w, pl->n), x = vdot(w, pl->u), y = vdot(w, pl->v);
            zmin = fmin(zmin, z);
            zmax = fmax(zmax, z);
            ax0 = fmin(ax0, x);
            ax1 = fmax(ax1, x);
            ay0 = fmin(ay0, y);
            ay1 = fmax(ay1, y);
        }
        if (zmin <= 0 && zmax >= 0) {
            hit[i] = true;
            x0 = fmin(x0, ax0);
            x1 = fmax(x1, ax1);
            y0 = fmin(y0, ay0);
            y1 = fmax(y1, ay1);
        }
    }
    if (!(x1 > x0) || !(y1 > y0)) {
        free(hit);
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "the slice plane meets no part");
    }
    if (o->focus && o->cut_part >= 0 && (size_t)o->cut_part < np && o->cut >= 0 &&
        (size_t)o->cut < now->parts[o->cut_part].ncuts) {
        const mg_eval_part *sp = &now->parts[o->cut_part];
        const mg_prism *sc = &sp->cuts[o->cut];
        /* the drawn model may have cuts the design lacks (ODF's flips, the optimiser's new cuts) */
        const mg_shape *sh = design && (size_t)o->cut < design->parts[o->cut_part].ncuts
                                 ? &design->parts[o->cut_part].cuts[o->cut].shape
                                 : &sc->shape;
        double fx0 = INFINITY, fx1 = -INFINITY, fy0 = INFINITY, fy1 = -INFINITY;
        for (size_t l = 0; l < sh->n; l++)
            for (size_t k = 0; k < sh->loops[l].n; k++) {
                const mg_vertex *w = &sh->loops[l].v[k];
                mg_vec3 q = mg_xform_apply(&sp->place, v3(sc->frame.origin.x + w->x * sc->frame.u.x + w->y * sc->frame.v.x,
                                                          sc->frame.origin.y + w->x * sc->frame.u.y + w->y * sc->frame.v.y,
                                                          sc->frame.origin.z + w->x * sc->frame.u.z + w->y * sc->frame.v.z));
                double x = vdot(vsub(q, pl->origin), pl->u), y = vdot(vsub(q, pl->origin), pl->v);
                fx0 = fmin(fx0, x);
                fx1 = fmax(fx1, x);
                fy0 = fmin(fy0, y);
                fy1 = fmax(fy1, y);
            }
        fx0 = fmax(fx0, x0);
        fx1 = fmin(fx1, x1);
        fy0 = fmax(fy0, y0);
        fy1 = fmin(fy1, y1);
        if (fx1 > fx0 && fy1 > fy0) {
            double m = fmax(0.3 * fmax(fx1 - fx0, fy1 - fy0), 3.0);
            x0 = fmax(x0, fx0 - m);
            x1 = fmin(x1, fx1 + m);
            y0 = fmax(y0, fy0 - m);
            y1 = fmin(y1, fy1 + m);
        }
    }
    double ext = fmax(x1 - x0, y1 - y0);
    x0 -= 0.06 * ext;
    x1 += 0.06 * ext;
    y0 -= 0.06 * ext;
    y1 += 0.06 * ext;
    int N = o->samples > 0 ? o->samples : 480;
    double h = fmax(x1 - x0, y1 - y0) / N;
    field fl = {(size_t)ceil((x1 - x0) / h) + 1, (size_t)ceil((y1 - y0) / h) + 1, x0, y0, h, NULL};
    size_t ns = fl.nx * fl.ny;
    size_t nf = np + 2;
    float *vals = malloc(ns * nf * sizeof *vals);
    if (!vals) {
        free(hit);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    long nsl = (long)ns;
#pragma omp parallel for schedule(dynamic, 64)
    for (long s = 0; s < nsl; s++) {
        size_t i = (size_t)s % fl.nx, j = (size_t)s / fl.nx;
        double x = x0 + h * (double)i, y = y0 + h * (double)j;
        mg_vec3 w = v3(pl->origin.x + x * pl->u.x + y * pl->v.x, pl->origin.y + x * pl->u.y + y * pl->v.y,
                       pl->origin.z + x * pl->u.z + y * pl->v.z);
        double m1 = INFINITY, m2 = INFINITY, gd = INFINITY;
        for (size_t p = 0; p < np; p++) {
            double f = hit[p] ? mg_eval_part_sdf(&now->parts[p], w, NULL) : INFINITY;
            vals[p * ns + (size_t)s] = (float)fmin(f, 1e30);
            if (f < m1) {
                m2 = m1;
                m1 = f;
            } else if (f < m2) {
                m2 = f;
            }
            if (design && hit[p])
                gd = fmin(gd, mg_eval_part_sdf(&design->parts[p], w, NULL));
        }
        vals[np * ns + (size_t)s] = (float)fmin(m2, 1e30);                 /* overlap: in two parts */
        vals[(np + 1) * ns + (size_t)s] = (float)fmin(fmax(gd, -m1), 1e30); /* gap */
        if (i == 0 || j == 0 || i + 1 == fl.nx || j + 1 == fl.ny) /* close contours at the frame */
            for (size_t q = 0; q < nf; q++)
                vals[q * ns + (size_t)s] = 1e30f;
    }
    /* SVG layout */
    double W = o->width_px > 0 ? o->width_px : 900;
    double pad = 24;
    svgmap sm = {x0, y1, (W - 2 * pad) / (x1 - x0), pad};
    double Hd = (y1 - y0) * sm.s + 2 * pad;
    /* legend rows */
    size_t nrows = np + 6 + (o->nmarkers > 0);
    double rowh = 20, Hl = 40 + rowh * (double)((nrows + 1) / 2);
    double Htot = Hd + Hl;
    mg_buf *b = out;
    mg_buf_printf(b, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
                     "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" viewBox=\"0 0 %.0f %.0f\" "
                     "font-family=\"Helvetica, Arial, sans-serif\" font-size=\"13\">\n",
                  W, Htot, W, Htot);
    mg_buf_printf(b, "<defs>\n"
                     " <pattern id=\"hatch-overlap\" patternUnits=\"userSpaceOnUse\" width=\"7\" height=\"7\" patternTransform=\"rotate(45)\">"
                     "<rect width=\"7\" height=\"7\" fill=\"#d62728\" fill-opacity=\"0.18\"/>"
                     "<line x1=\"0\" y1=\"0\" x2=\"0\" y2=\"7\" stroke=\"#d62728\" stroke-width=\"2.4\"/></pattern>\n"
                     " <pattern id=\"hatch-gap\" patternUnits=\"userSpaceOnUse\" width=\"7\" height=\"7\" patternTransform=\"rotate(-45)\">"
                     "<rect width=\"7\" height=\"7\" fill=\"#1f5fd6\" fill-opacity=\"0.12\"/>"
                     "<line x1=\"0\" y1=\"0\" x2=\"0\" y2=\"7\" stroke=\"#1f5fd6\" stroke-width=\"2.0\"/></pattern>\n"
                     "</defs>\n");
    mg_buf_printf(b, "<rect width=\"100%%\" height=\"100%%\" fill=\"#f7f7f5\"/>\n");
    if (o->title) {
        mg_buf_printf(b, "<text x=\"%.1f\" y=\"16\" font-size=\"14\" font-weight=\"bold\">", pad);
        xml_text(b, o->title);
        mg_buf_printf(b, "</text>\n");
    }
    mg_slice_stats stl;
    memset(&stl, 0, sizeof stl);
    for (size_t p = 0; p < np; p++) {
        if (!hit[p])
            continue;
        char hex[8];
        mg_part_color_hex(p, hex);
        fl.v = vals + p * ns;
        mg_buf_printf(b, "<path class=\"part\" data-part=\"");
        xml_text(b, now->parts[p].src->name);
        mg_buf_printf(b, "\" fill=\"%s\" fill-opacity=\"0.78\" fill-rule=\"evenodd\" stroke=\"#222\" stroke-width=\"1.1\" d=\"", hex);
        double a = contour_path(&fl, &sm, b);
        if (p < 16)
            stl.part_area[p] = a;
        mg_buf_printf(b, "\"/>\n");
    }
    fl.v = vals + np * ns;
    mg_buf_printf(b, "<path class=\"overlap\" fill=\"url(#hatch-overlap)\" fill-rule=\"evenodd\" stroke=\"#d62728\" stroke-width=\"0.8\" d=\"");
    stl.overlap_area = contour_path(&fl, &sm, b);
    mg_buf_printf(b, "\"/>\n");
    if (design) {
        fl.v = vals + (np + 1) * ns;
        mg_buf_printf(b, "<path class=\"gap\" fill=\"url(#hatch-gap)\" fill-rule=\"evenodd\" stroke=\"#1f5fd6\" stroke-width=\"0.8\" d=\"");
        stl.gap_area = contour_path(&fl, &sm, b);
        mg_buf_printf(b, "\"/>\n");
    }
    free(vals);
    /* exact profiles of the cuts parallel to the plane that reach it, clipped to the frame */
    mg_buf_printf(b, "<clipPath id=\"frame\"><rect x=\"%.2f\" y=\"%.2f\" width=\"%.2f\" height=\"%.2f\"/></clipPath>\n"
                     "<g class=\"profiles\" clip-path=\"url(#frame)\">\n",
                  SX(&sm, x0), SY(&sm, y1), (x1 - x0) * sm.s, (y1 - y0) * sm.s);
    double rshow = -1;
    mg_error e2;
    mg_status st = MG_OK;
    for (size_t p = 0; p < np && st == MG_OK; p++) {
        const mg_eval_part *sp = &now->parts[p];
        for (size_t c = 0; c < sp->ncuts; c++) {
            const mg_prism *sc = &sp->cuts[c];
            mg_vec3 o0 = mg_xform_apply(&sp->place, sc->frame.origin);
            mg_vec3 o1 = mg_xform_apply(&sp->place, v3(sc->frame.origin.x + sc->frame.n.x,
                                                       sc->frame.origin.y + sc->frame.n.y,
                                                       sc->frame.origin.z + sc->frame.n.z));
            mg_vec3 nw = vsub(o1, o0);
            double cosang = vdot(nw, pl->n);
            if (fabs(fabs(cosang) - 1) > 1e-9)
                continue;
            double zc = vdot(vsub(pl->origin, o0), nw);
            bool named = o->cut_part == (long)p && o->cut == (long)c;
            if (zc < sc->zlo - 1e-9 && !named)
                continue;
            char hex[8];
            mg_part_color_hex(p, hex);
            const char *dark = "#1b1b1b";
            (void)hex;
            /* a method's model may have cuts the design lacks (ODF's flipped residuals) */
            const mg_prism *dc = design && c < design->parts[p].ncuts ? &design->parts[p].cuts[c] : NULL;
            if (o->method) {
                if (dc) {
                    mg_buf_printf(b, "<path class=\"design\" fill=\"none\" stroke=\"%s\" stroke-width=\"1.3\" stroke-dasharray=\"7 4\" d=\"", dark);
                    shape_path(&dc->shape, sp, &sc->frame, pl, &sm, b);
                    mg_buf_printf(b, "\"/>\n");
                }
                if (o->method_radius > 0) {
                    mg_shape mp = {0};
                    mg_error_clear(&e2);
                    if (mg_shape_mill_path(&sc->shape, o->method_radius, &mp, &e2) == MG_OK) {
                        mg_buf_printf(b, "<path class=\"millpath\" fill=\"none\" stroke=\"#7a2fbf\" stroke-width=\"1.6\" stroke-dasharray=\"1.5 3.5\" stroke-linecap=\"round\" d=\"");
                        shape_path(&mp, sp, &sc->frame, pl, &sm, b);
                        mg_buf_printf(b, "\"/>\n");
                    }
                    mg_shape_free(&mp);
                }
            } else if (dc) {
                mg_buf_printf(b, "<path class=\"design\" fill=\"none\" stroke=\"%s\" stroke-width=\"1.3\" stroke-dasharray=\"7 4\" d=\"", dark);
                shape_path(&dc->shape, sp, &sc->frame, pl, &sm, b);
                mg_buf_printf(b, "\"/>\n");
                if (sp->radius[c] > 0) {
                    mg_shape mp = {0};
                    mg_error_clear(&e2);
                    if (mg_shape_mill_path(&dc->shape, sp->radius[c], &mp, &e2) == MG_OK) {
                        mg_buf_printf(b, "<path class=\"millpath\" fill=\"none\" stroke=\"#7a2fbf\" stroke-width=\"1.6\" stroke-dasharray=\"1.5 3.5\" stroke-linecap=\"round\" d=\"");
                        shape_path(&mp, sp, &sc->frame, pl, &sm, b);
                        mg_buf_printf(b, "\"/>\n");
                    }
                    mg_shape_free(&mp);
                }
            }
            mg_buf_printf(b, "<path class=\"%s\" fill=\"none\" stroke=\"%s\" stroke-width=\"1.5\" d=\"",
                          o->method ? (dc ? "method" : "method extra") : "opened", dark);
            shape_path(&sc->shape, sp, &sc->frame, pl, &sm, b);
            mg_buf_printf(b, "\"/>\n");
            if (sp->radius[c] > rshow)
                rshow = sp->radius[c];
        }
    }
    mg_buf_printf(b, "</g>\n");
    /* markers (non-millable places) at their projections, inside the frame */
    for (size_t k = 0; k < o->nmarkers; k++) {
        mg_vec3 w = vsub(o->markers[k].world, pl->origin);
        double x = vdot(w, pl->u), y = vdot(w, pl->v);
        if (!(x >= x0 && x <= x1 && y >= y0 && y <= y1))
            continue;
        double X = SX(&sm, x), Y = SY(&sm, y), q = 6;
        mg_buf_printf(b, "<g class=\"nonmillable\" data-x=\"%.4f\" data-y=\"%.4f\">"
                         "<circle cx=\"%.2f\" cy=\"%.2f\" r=\"%.1f\" fill=\"none\" stroke=\"#e8000b\" stroke-width=\"2\"/>"
                         "<path d=\"M%.2f %.2fL%.2f %.2fM%.2f %.2fL%.2f %.2f\" stroke=\"#e8000b\" stroke-width=\"2\"/>",
                      x, y, X, Y, q + 3, X - q, Y - q, X + q, Y + q, X - q, Y + q, X + q, Y - q);
        if (o->markers[k].label) {
            mg_buf_printf(b, "<text x=\"%.2f\" y=\"%.2f\" fill=\"#b00008\" font-size=\"12\" stroke=\"#f7f7f5\" stroke-width=\"3\" paint-order=\"stroke\">",
                          X + q + 5, Y - q);
            xml_text(b, o->markers[k].label);
            mg_buf_printf(b, "</text>");
        }
        mg_buf_printf(b, "</g>\n");
    }
    /* scale bar */
    double bar = nice_len((x1 - x0) * 0.2);
    double bx = pad, by = Hd - 8;
    mg_buf_printf(b, "<g class=\"scalebar\"><rect x=\"%.1f\" y=\"%.1f\" width=\"%.2f\" height=\"5\" fill=\"#222\"/>"
                     "<text x=\"%.1f\" y=\"%.1f\">%g mm</text></g>\n",
                  bx, by - 5, bar * sm.s, bx + bar * sm.s + 6, by + 1, bar);
    /* legend */
    double ly = Hd + 22, colw = (W - 2 * pad) / 2;
    size_t row = 0;
#define LEG_POS(k) double lx = pad + colw * (double)((k) % 2), yy = ly + rowh * (double)((k) / 2)
    for (size_t p = 0; p < np; p++, row++) {
        LEG_POS(row);
        char hex[8];
        mg_part_color_hex(p, hex);
        mg_buf_printf(b, "<rect x=\"%.1f\" y=\"%.1f\" width=\"26\" height=\"12\" fill=\"%s\" fill-opacity=\"0.78\" stroke=\"#222\"/>"
                         "<text x=\"%.1f\" y=\"%.1f\">part ",
                      lx, yy - 10, hex, lx + 34, yy);
        xml_text(b, now->parts[p].src->name);
        mg_buf_printf(b, "%s</text>\n", hit[p] ? "" : " (not in this plane)");
    }
    {
        LEG_POS(row);
        row++;
        mg_buf_printf(b, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#1b1b1b\" stroke-width=\"1.3\" stroke-dasharray=\"7 4\"/>"
                         "<text x=\"%.1f\" y=\"%.1f\">design profile (r = 0)</text>\n",
                      lx, yy - 4, lx + 26, yy - 4, lx + 34, yy);
    }
    {
        LEG_POS(row);
        row++;
        mg_buf_printf(b, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#1b1b1b\" stroke-width=\"1.5\"/>"
                         "<text x=\"%.1f\" y=\"%.1f\">",
                      lx, yy - 4, lx + 26, yy - 4, lx + 34, yy);
        if (o->method) {
            xml_text(b, o->method);
            mg_buf_printf(b, " profile as milled (r = %g mm)</text>\n", o->method_radius);
        } else {
            mg_buf_printf(b, "opened profile (r = %g mm)</text>\n", rshow > 0 ? rshow : now->radius);
        }
    }
    {
        LEG_POS(row);
        row++;
        mg_buf_printf(b, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#7a2fbf\" stroke-width=\"1.6\" stroke-dasharray=\"1.5 3.5\" stroke-linecap=\"round\"/>"
                         "<text x=\"%.1f\" y=\"%.1f\">mill path (bit centre)</text>\n",
                      lx, yy - 4, lx + 26, yy - 4, lx + 34, yy);
    }
    {
        LEG_POS(row);
        row++;
        mg_buf_printf(b, "<rect x=\"%.1f\" y=\"%.1f\" width=\"26\" height=\"12\" fill=\"url(#hatch-overlap)\" stroke=\"#d62728\"/>"
                         "<text x=\"%.1f\" y=\"%.1f\">overlap (two parts): %.2f mm&#178;</text>\n",
                      lx, yy - 10, lx + 34, yy, stl.overlap_area);
    }
    {
        LEG_POS(row);
        row++;
        mg_buf_printf(b, "<rect x=\"%.1f\" y=\"%.1f\" width=\"26\" height=\"12\" fill=\"url(#hatch-gap)\" stroke=\"#1f5fd6\"/>"
                         "<text x=\"%.1f\" y=\"%.1f\">gap (design material now missing): %.2f mm&#178;</text>\n",
                      lx, yy - 10, lx + 34, yy, stl.gap_area);
    }
    if (o->nmarkers > 0) {
        LEG_POS(row);
        row++;
        mg_buf_printf(b, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"6\" fill=\"none\" stroke=\"#e8000b\" stroke-width=\"2\"/>"
                         "<text x=\"%.1f\" y=\"%.1f\">not millable: worst deviation of a cut (%zu)</text>\n",
                      lx + 13, yy - 4, lx + 34, yy, o->nmarkers);
    }
#undef LEG_POS
    mg_buf_printf(b, "</svg>\n");
    free(hit);
    if (stats)
        *stats = stl;
    if (b->failed)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (svg)");
    return st;
}

mg_status mg_slice_svg(const mg_eval *now, const mg_eval *design, const mg_slice_opts *o,
                       mg_buf *out, mg_error *err)
{
    return mg_slice_svg_stats(now, design, o, out, NULL, err);
}

mg_slice_opts mg_slice_opts_default(void)
{
    mg_slice_opts o;
    memset(&o, 0, sizeof o);
    o.cut_part = -1;
    o.cut = -1;
    o.samples = 480;
    o.width_px = 900;
    return o;
}
