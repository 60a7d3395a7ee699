/* cam exports for other CAM programs: DXF R12 (LINE and ARC entities, one layer per
 * shape) and SVG in millimetres. Coordinates are the setup's machine x, y in mm with
 * 6 decimals. */
#include "cam_internal.h"

#include <math.h>
#include <stdio.h>

static double clean(double v) { return fabs(v) < 5e-7 ? 0 : v; }

void mg_cam_dxf(const mg_cam_layer *layers, size_t n, mg_buf *out)
{
    mg_buf_printf(out, "0\nSECTION\n2\nHEADER\n9\n$ACADVER\n1\nAC1009\n9\n$INSUNITS\n70\n4\n0\nENDSEC\n");
    mg_buf_printf(out, "0\nSECTION\n2\nTABLES\n0\nTABLE\n2\nLAYER\n70\n%zu\n", n);
    for (size_t i = 0; i < n; i++)
        mg_buf_printf(out, "0\nLAYER\n2\n%s\n70\n0\n62\n%d\n6\nCONTINUOUS\n", layers[i].name, layers[i].aci);
    mg_buf_printf(out, "0\nENDTAB\n0\nENDSEC\n0\nSECTION\n2\nENTITIES\n");
    for (size_t i = 0; i < n; i++) {
        const mg_shape *s = layers[i].shape;
        for (size_t l = 0; l < s->n; l++) {
            const mg_loop *lp = &s->loops[l];
            for (size_t k = 0; k < lp->n; k++) {
                mg_vertex a = lp->v[k], b = lp->v[(k + 1) % lp->n];
                mg_arc arc;
                if (mg_seg_arc(a, b, &arc)) {
                    /* DXF arcs run counter-clockwise from start to end angle. */
                    double t0 = atan2(a.y - arc.c.y, a.x - arc.c.x) * 180 / MG_PI;
                    double t1 = atan2(b.y - arc.c.y, b.x - arc.c.x) * 180 / MG_PI;
                    if (a.bulge < 0) {
                        double t = t0;
                        t0 = t1;
                        t1 = t;
                    }
                    mg_buf_printf(out, "0\nARC\n8\n%s\n10\n%.6f\n20\n%.6f\n30\n0.0\n40\n%.6f\n50\n%.6f\n51\n%.6f\n",
                                  layers[i].name, clean(arc.c.x), clean(arc.c.y), arc.r, clean(t0), clean(t1));
                } else {
                    mg_buf_printf(out, "0\nLINE\n8\n%s\n10\n%.6f\n20\n%.6f\n30\n0.0\n11\n%.6f\n21\n%.6f\n31\n0.0\n",
                                  layers[i].name, clean(a.x), clean(a.y), clean(b.x), clean(b.y));
                }
            }
        }
    }
    mg_buf_printf(out, "0\nENDSEC\n0\nEOF\n");
}

void cam_xml_escape(mg_buf *out, const char *s)
{
    for (; s && *s; s++) {
        if (*s == '<')
            mg_buf_printf(out, "&lt;");
        else if (*s == '>')
            mg_buf_printf(out, "&gt;");
        else if (*s == '&')
            mg_buf_printf(out, "&amp;");
        else
            mg_buf_append(out, s, 1);
    }
}

void mg_cam_svg(const mg_cam_layer *layers, size_t n, const char *title, mg_buf *out)
{
    mg_bbox2 b = {INFINITY, INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < n; i++) {
        mg_bbox2 s = mg_shape_bbox(layers[i].shape);
        if (s.minx > s.maxx)
            continue;
        b.minx = fmin(b.minx, s.minx);
        b.miny = fmin(b.miny, s.miny);
        b.maxx = fmax(b.maxx, s.maxx);
        b.maxy = fmax(b.maxy, s.maxy);
    }
    if (b.minx > b.maxx)
        b = (mg_bbox2){0, 0, 1, 1};
    /* The zero is always in the picture. */
    b = (mg_bbox2){fmin(b.minx, 0), fmin(b.miny, 0), fmax(b.maxx, 0), fmax(b.maxy, 0)};
    double m = 2, w = b.maxx - b.minx + 2 * m, h = b.maxy - b.miny + 2 * m;
    /* y up: drawing y = -machine y. */
    mg_buf_printf(out,
                  "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
                  "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.3fmm\" height=\"%.3fmm\" "
                  "viewBox=\"%.6f %.6f %.6f %.6f\">\n",
                  w, h, clean(b.minx - m), clean(-b.maxy - m), w, h);
    if (title) {
        mg_buf_printf(out, "<title>");
        cam_xml_escape(out, title);
        mg_buf_printf(out, "</title>\n");
    }
    /* The work zero X0 Y0. */
    mg_buf_printf(out,
                  "<g id=\"zero\" stroke=\"#c00\" stroke-width=\"0.3\"><path d=\"M-3 0 L3 0 M0 -3 L0 3\"/>"
                  "<circle cx=\"0\" cy=\"0\" r=\"1.2\" fill=\"none\"/></g>\n"
                  "<text x=\"1.5\" y=\"-1.5\" font-size=\"2.5\" fill=\"#c00\" stroke=\"none\">X0 Y0</text>\n");
    for (size_t i = 0; i < n; i++) {
        const mg_shape *s = layers[i].shape;
        mg_buf_printf(out, "<path id=\"%s\" fill=\"none\" stroke=\"%s\" stroke-width=\"0.2\" d=\"", layers[i].name,
                      layers[i].color);
        for (size_t l = 0; l < s->n; l++) {
            const mg_loop *lp = &s->loops[l];
            mg_buf_printf(out, "%sM%.6f %.6f", l ? " " : "", clean(lp->v[0].x), clean(-lp->v[0].y));
            for (size_t k = 0; k < lp->n; k++) {
                mg_vertex a = lp->v[k], c = lp->v[(k + 1) % lp->n];
                mg_arc arc;
                if (mg_seg_arc(a, c, &arc))
                    /* Flipped y: a counter-clockwise arc has sweep-flag 0. */
                    mg_buf_printf(out, " A%.6f %.6f 0 0 %d %.6f %.6f", arc.r, arc.r, a.bulge < 0 ? 1 : 0, clean(c.x),
                                  clean(-c.y));
                else if (k + 1 < lp->n)
                    mg_buf_printf(out, " L%.6f %.6f", clean(c.x), clean(-c.y));
            }
            mg_buf_printf(out, " Z");
        }
        mg_buf_printf(out, "\"/>\n");
    }
    mg_buf_printf(out, "</svg>\n");
}
