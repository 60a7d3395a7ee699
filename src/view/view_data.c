/* The page's data block: JSON with base64 of quantised arrays (src/view). */
#include "view_data.h"

#include "migumi/vec.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void vw_poly_free(vw_poly *p)
{
    free(p->p);
    free(p->len);
    memset(p, 0, sizeof *p);
}

static mg_status grow(void **ptr, size_t *cap, size_t need, size_t elem, mg_error *err)
{
    if (need <= *cap)
        return MG_OK;
    size_t nc = *cap ? *cap : 64;
    while (nc < need)
        nc *= 2;
    void *q = realloc(*ptr, nc * elem);
    if (!q)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (viewer data)");
    *ptr = q;
    *cap = nc;
    return MG_OK;
}

static mg_status poly_point(vw_poly *p, mg_vec3 w, mg_error *err)
{
    mg_status st = grow((void **)&p->p, &p->capp, 3 * (p->np + 1), sizeof(double), err);
    if (st)
        return st;
    p->p[3 * p->np] = w.x;
    p->p[3 * p->np + 1] = w.y;
    p->p[3 * p->np + 2] = w.z;
    p->np++;
    return MG_OK;
}

/* Points of segment a -> b (a excluded at the end: the loop closes itself). */
static mg_status flatten_segment(vw_poly *p, mg_vertex a, mg_vertex b, const mg_frame *f, double z, double tol,
                                 mg_error *err)
{
    mg_status st = poly_point(p, mg_frame_to_world(f, a.x, a.y, z), err);
    mg_arc arc;
    if (st || !mg_seg_arc(a, b, &arc))
        return st;
    /* chord error r (1 - cos(step / 2)) <= tol */
    double step = arc.r > tol ? 2.0 * acos(1.0 - tol / arc.r) : MG_PI / 2;
    int n = (int)ceil(fabs(arc.sweep) / fmax(step, 1e-3));
    n = n < 2 ? 2 : (n > 64 ? 64 : n);
    /* interior points a little outside the arc, so that the polyline keeps the arc's
     * area (the page's overlap and gap areas stay right): R = r sqrt(theta / sin theta) */
    double th = fabs(arc.sweep) / n, rr = arc.r * sqrt(th / sin(th));
    for (int k = 1; k < n && !st; k++) {
        double t = arc.a0 + arc.sweep * k / n;
        st = poly_point(p, mg_frame_to_world(f, arc.c.x + rr * cos(t), arc.c.y + rr * sin(t), z), err);
    }
    return st;
}

mg_status vw_poly_add_shape(vw_poly *p, const mg_shape *s, const mg_frame *f, double z, double tol,
                            mg_error *err)
{
    for (size_t i = 0; i < s->n; i++) {
        const mg_loop *l = &s->loops[i];
        size_t start = p->np;
        for (size_t k = 0; k < l->n; k++) {
            mg_status st = flatten_segment(p, l->v[k], l->v[(k + 1) % l->n], f, z, tol, err);
            if (st)
                return st;
        }
        mg_status st = grow((void **)&p->len, &p->capl, p->nl + 1, sizeof(uint32_t), err);
        if (st)
            return st;
        p->len[p->nl++] = (uint32_t)(p->np - start);
    }
    return MG_OK;
}

void vw_json_str(mg_buf *b, const char *s)
{
    mg_buf_append(b, "\"", 1);
    for (const unsigned char *c = (const unsigned char *)(s ? s : ""); *c; c++) {
        /* '<', '>' and '&' escaped so that no text can close the <script> block */
        if (*c == '"' || *c == '\\')
            mg_buf_printf(b, "\\%c", *c);
        else if (*c < 0x20 || *c == '<' || *c == '>' || *c == '&')
            mg_buf_printf(b, "\\u%04x", *c);
        else
            mg_buf_append(b, c, 1);
    }
    mg_buf_append(b, "\"", 1);
}

void vw_json_num(mg_buf *b, double v)
{
    if (!isfinite(v)) {
        mg_buf_append(b, "null", 4);
        return;
    }
    if (v == 0)
        v = 0; /* no "-0" */
    mg_buf_printf(b, "%.6g", v);
}

void vw_base64(mg_buf *b, const unsigned char *d, size_t n)
{
    static const char tab[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    char out[4];
    for (size_t i = 0; i < n; i += 3) {
        unsigned v = (unsigned)d[i] << 16;
        if (i + 1 < n)
            v |= (unsigned)d[i + 1] << 8;
        if (i + 2 < n)
            v |= d[i + 2];
        out[0] = tab[(v >> 18) & 63];
        out[1] = tab[(v >> 12) & 63];
        out[2] = i + 1 < n ? tab[(v >> 6) & 63] : '=';
        out[3] = i + 2 < n ? tab[v & 63] : '=';
        mg_buf_append(b, out, 4);
    }
}

static uint16_t quantise(double x, double lo, double hi)
{
    double t = hi > lo ? (x - lo) / (hi - lo) : 0.5;
    t = t < 0 ? 0 : (t > 1 ? 1 : t);
    return (uint16_t)lround(t * 65535.0);
}

/* Little-endian uint16 xyz of n points, base64. */
static void put_points(mg_buf *b, const double *p, size_t n, const vw_qbox *q)
{
    unsigned char *raw = malloc(n * 6 + 1);
    if (!raw) {
        b->failed = true;
        return;
    }
    for (size_t i = 0; i < n; i++) {
        uint16_t c[3] = {quantise(p[3 * i], q->lo.x, q->hi.x), quantise(p[3 * i + 1], q->lo.y, q->hi.y),
                         quantise(p[3 * i + 2], q->lo.z, q->hi.z)};
        for (int k = 0; k < 3; k++) {
            raw[6 * i + 2 * (size_t)k] = (unsigned char)(c[k] & 0xff);
            raw[6 * i + 2 * (size_t)k + 1] = (unsigned char)(c[k] >> 8);
        }
    }
    mg_buf_append(b, "\"", 1);
    vw_base64(b, raw, n * 6);
    mg_buf_append(b, "\"", 1);
    free(raw);
}

void vw_json_poly(mg_buf *b, const vw_poly *p, const vw_qbox *q)
{
    mg_buf_append(b, "{\"n\":[", 6);
    for (size_t i = 0; i < p->nl; i++)
        mg_buf_printf(b, "%s%u", i ? "," : "", (unsigned)p->len[i]);
    mg_buf_append(b, "],\"p\":", 6);
    put_points(b, p->p, p->np, q);
    mg_buf_append(b, "}", 1);
}

void vw_json_mesh(mg_buf *b, const double *v, size_t nv, const uint32_t *t, size_t nt, const vw_qbox *q)
{
    /* indices as uint16 when they fit: most viewer meshes have fewer than 65536 vertices */
    size_t w = nv <= 65535 ? 2 : 4;
    mg_buf_printf(b, "{\"nv\":%zu,\"nt\":%zu,\"iw\":%zu,\"v\":", nv, nt, w);
    put_points(b, v, nv, q);
    unsigned char *raw = malloc(3 * nt * w + 1);
    if (!raw) {
        b->failed = true;
        return;
    }
    for (size_t i = 0; i < 3 * nt; i++)
        for (size_t k = 0; k < w; k++)
            raw[w * i + k] = (unsigned char)((t[i] >> (8 * k)) & 0xff);
    mg_buf_append(b, ",\"t\":\"", 6);
    vw_base64(b, raw, 3 * nt * w);
    mg_buf_append(b, "\"}", 2);
    free(raw);
}
