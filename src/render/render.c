/* CPU rasteriser for joint pictures: z-buffer, soft shadow map, SSAO, outlines. */
#include "migumi/render.h"

#include <math.h>
#include <png.h>
#include <stdlib.h>
#include <string.h>

static inline mg_vec3 v3(double x, double y, double z) { return (mg_vec3){x, y, z}; }
static inline mg_vec3 vsub(mg_vec3 a, mg_vec3 b) { return v3(a.x - b.x, a.y - b.y, a.z - b.z); }
static inline mg_vec3 vadd(mg_vec3 a, mg_vec3 b) { return v3(a.x + b.x, a.y + b.y, a.z + b.z); }
static inline mg_vec3 vscale(mg_vec3 a, double k) { return v3(a.x * k, a.y * k, a.z * k); }
static inline double vdot(mg_vec3 a, mg_vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
static inline mg_vec3 vcross(mg_vec3 a, mg_vec3 b)
{
    return v3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}
static inline mg_vec3 vnorm(mg_vec3 a)
{
    double l = sqrt(vdot(a, a));
    return l > 0 ? vscale(a, 1 / l) : a;
}

bool mg_view_parse(const char *s, mg_view *out)
{
    static const char *const names[] = {"iso", "front", "top", "side"};
    for (int i = 0; i < 4; i++)
        if (!strcmp(s, names[i])) {
            *out = (mg_view)i;
            return true;
        }
    return false;
}

static const unsigned char PALETTE[8][3] = {
    {74, 150, 212},  /* blue */
    {232, 133, 68},  /* orange */
    {116, 186, 84},  /* green */
    {166, 118, 204}, /* purple */
    {222, 92, 96},   /* red */
    {64, 180, 172},  /* teal */
    {226, 190, 70},  /* yellow */
    {150, 150, 156}, /* grey */
};

void mg_part_color(size_t i, double rgb[3])
{
    for (int k = 0; k < 3; k++)
        rgb[k] = PALETTE[i % 8][k] / 255.0;
}

void mg_part_color_hex(size_t i, char buf[8])
{
    static const char hx[] = "0123456789abcdef";
    buf[0] = '#';
    for (int k = 0; k < 3; k++) {
        buf[1 + 2 * k] = hx[PALETTE[i % 8][k] >> 4];
        buf[2 + 2 * k] = hx[PALETTE[i % 8][k] & 15];
    }
    buf[7] = '\0';
}

void mg_image_free(mg_image *im)
{
    free(im->rgb);
    im->rgb = NULL;
    im->w = im->h = 0;
}

/* ---- PNG ---- */
typedef struct png_mem { mg_buf b; } png_mem;
static void png_mem_write(png_structp png, png_bytep data, png_size_t len)
{
    png_mem *m = png_get_io_ptr(png);
    mg_buf_append(&m->b, data, len);
}
static void png_mem_flush(png_structp png) { (void)png; }

mg_status mg_image_write_png(const mg_image *im, const char *path, mg_error *err)
{
    png_mem mem = {{0}};
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    png_bytep *rows = malloc((size_t)(im->h > 0 ? im->h : 1) * sizeof *rows);
    if (!png || !info || !rows) {
        png_destroy_write_struct(&png, &info);
        free(rows);
        return mg_fail(err, MG_ERR_NOMEM, path, 0, 0, "out of memory (png)");
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        free(rows);
        mg_buf_free(&mem.b);
        return mg_fail(err, MG_ERR_INTERNAL, path, 0, 0, "libpng failed");
    }
    png_set_write_fn(png, &mem, png_mem_write, png_mem_flush);
    png_set_IHDR(png, info, (png_uint_32)im->w, (png_uint_32)im->h, 8, PNG_COLOR_TYPE_RGB,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    for (int y = 0; y < im->h; y++)
        rows[y] = im->rgb + (size_t)y * (size_t)im->w * 3;
    png_set_rows(png, info, rows);
    png_write_png(png, info, PNG_TRANSFORM_IDENTITY, NULL);
    png_destroy_write_struct(&png, &info);
    free(rows);
    if (mem.b.failed) {
        mg_buf_free(&mem.b);
        return mg_fail(err, MG_ERR_NOMEM, path, 0, 0, "out of memory (png)");
    }
    mg_status st = mg_write_file_atomic(path, mem.b.data, mem.b.len, err);
    mg_buf_free(&mem.b);
    return st;
}

/* ---- rasteriser ---- */
typedef struct sv { float x, y, d; } sv; /* screen x, y and depth */

typedef struct raster {
    int W, H;
    float *depth;
    int *id;     /* triangle-owner mesh index, -1 = none */
    float *nrm;  /* 3 per pixel */
} raster;

/* Rasterise the triangles of all meshes into r (rows [y0, y1)). Triangles facing away
 * (cull > 0) are skipped. */
static void raster_band(raster *r, int y0, int y1, const sv *const *sc, const mg_mesh *meshes,
                        const float *const *tn, size_t n, bool write_id)
{
    for (size_t m = 0; m < n; m++) {
        const mg_mesh *me = &meshes[m];
        const sv *s = sc[m];
        for (size_t t = 0; t < me->nt; t++) {
            const sv a = s[me->t[3 * t]], b = s[me->t[3 * t + 1]], c = s[me->t[3 * t + 2]];
            float area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
            if (!(area < 0)) /* screen y points down: front faces have negative area */
                continue;
            float minx = fminf(a.x, fminf(b.x, c.x)), maxx = fmaxf(a.x, fmaxf(b.x, c.x));
            float miny = fminf(a.y, fminf(b.y, c.y)), maxy = fmaxf(a.y, fmaxf(b.y, c.y));
            int ix0 = (int)fmaxf(0, floorf(minx)), ix1 = (int)fminf((float)r->W - 1, ceilf(maxx));
            int iy0 = (int)fmaxf((float)y0, floorf(miny)), iy1 = (int)fminf((float)y1 - 1, ceilf(maxy));
            if (ix0 > ix1 || iy0 > iy1)
                continue;
            float inv = 1.0f / area;
            for (int y = iy0; y <= iy1; y++) {
                float py = (float)y + 0.5f;
                for (int x = ix0; x <= ix1; x++) {
                    float px = (float)x + 0.5f;
                    float w0 = ((b.x - px) * (c.y - py) - (b.y - py) * (c.x - px)) * inv;
                    float w1 = ((c.x - px) * (a.y - py) - (c.y - py) * (a.x - px)) * inv;
                    float w2 = 1.0f - w0 - w1;
                    if (w0 < 0 || w1 < 0 || w2 < 0)
                        continue;
                    float d = w0 * a.d + w1 * b.d + w2 * c.d;
                    size_t pi = (size_t)y * (size_t)r->W + (size_t)x;
                    if (d < r->depth[pi]) {
                        r->depth[pi] = d;
                        if (write_id) {
                            r->id[pi] = (int)m;
                            r->nrm[3 * pi] = tn[m][3 * t];
                            r->nrm[3 * pi + 1] = tn[m][3 * t + 1];
                            r->nrm[3 * pi + 2] = tn[m][3 * t + 2];
                        }
                    }
                }
            }
        }
    }
}

typedef struct view3 { mg_vec3 r, u, f; } view3;

static view3 make_view(mg_vec3 f, mg_vec3 up)
{
    view3 v;
    v.f = vnorm(f);
    v.r = vnorm(vcross(v.f, up));
    v.u = vcross(v.r, v.f);
    return v;
}

static void project_all(const mg_mesh *meshes, size_t n, const view3 *v, double cx, double cy,
                        double scale, int W, int H, sv **out)
{
    for (size_t m = 0; m < n; m++) {
        const mg_mesh *me = &meshes[m];
        long nv = (long)me->nv;
        sv *s = out[m];
#pragma omp parallel for schedule(static)
        for (long i = 0; i < nv; i++) {
            mg_vec3 p = v3(me->v[3 * i], me->v[3 * i + 1], me->v[3 * i + 2]);
            s[i].x = (float)(W * 0.5 + (vdot(p, v->r) - cx) * scale);
            s[i].y = (float)(H * 0.5 - (vdot(p, v->u) - cy) * scale);
            s[i].d = (float)vdot(p, v->f);
        }
    }
}

static mg_status raster_alloc(raster *r, int W, int H, bool full)
{
    size_t np = (size_t)W * (size_t)H;
    r->W = W;
    r->H = H;
    r->depth = malloc(np * sizeof *r->depth);
    r->id = full ? malloc(np * sizeof *r->id) : NULL;
    r->nrm = full ? malloc(np * 3 * sizeof *r->nrm) : NULL;
    if (!r->depth || (full && (!r->id || !r->nrm)))
        return MG_ERR_NOMEM;
    for (size_t i = 0; i < np; i++) {
        r->depth[i] = INFINITY;
        if (full)
            r->id[i] = -1;
    }
    return MG_OK;
}

static void raster_free(raster *r)
{
    free(r->depth);
    free(r->id);
    free(r->nrm);
}

static void raster_run(raster *r, sv **sc, const mg_mesh *meshes, float **tn, size_t n, bool ids)
{
    const int bands = 64;
    int bh = (r->H + bands - 1) / bands;
#pragma omp parallel for schedule(dynamic, 1)
    for (int b = 0; b < bands; b++) {
        int y0 = b * bh, y1 = y0 + bh < r->H ? y0 + bh : r->H;
        if (y0 < y1)
            raster_band(r, y0, y1, (const sv *const *)sc, meshes, (const float *const *)tn, n, ids);
    }
}

typedef struct shadowmap {
    raster r;
    view3 v;
    double cx, cy, scale, texel;
} shadowmap;

static double shadow_lit(const shadowmap *sm, mg_vec3 p, double bias)
{
    double x = sm->r.W * 0.5 + (vdot(p, sm->v.r) - sm->cx) * sm->scale;
    double y = sm->r.H * 0.5 - (vdot(p, sm->v.u) - sm->cy) * sm->scale;
    double d = vdot(p, sm->v.f);
    int lit = 0, tot = 0;
    for (int j = -3; j <= 3; j++)
        for (int i = -3; i <= 3; i++) {
            int xi = (int)floor(x + 1.5 * i), yi = (int)floor(y + 1.5 * j);
            tot++;
            if (xi < 0 || yi < 0 || xi >= sm->r.W || yi >= sm->r.H) {
                lit++;
                continue;
            }
            float dm = sm->r.depth[(size_t)yi * (size_t)sm->r.W + (size_t)xi];
            if (d - bias <= dm)
                lit++;
        }
    return (double)lit / tot;
}

mg_status mg_render_meshes(const mg_mesh *meshes, const size_t *colors, size_t n,
                           const mg_render_opts *o, mg_image *out, mg_error *err)
{
    memset(out, 0, sizeof *out);
    int W = o && o->width > 0 ? o->width : 960, H = o && o->height > 0 ? o->height : 720;
    if (W > 8192 || H > 8192)
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "image too large (at most 8192 x 8192)");
    int ss = o && o->supersample > 0 ? o->supersample : 2;
    if (ss > 4)
        ss = 4;
    int SW = W * ss, SH = H * ss;
    mg_view view = o ? o->view : MG_VIEW_ISO;
    view3 v;
    switch (view) {
    case MG_VIEW_FRONT: v = make_view(v3(0, 1, 0), v3(0, 0, 1)); break;
    case MG_VIEW_TOP: v = make_view(v3(0, 0, -1), v3(0, 1, 0)); break;
    case MG_VIEW_SIDE: v = make_view(v3(-1, 0, 0), v3(0, 0, 1)); break;
    default: v = make_view(v3(-1.0, 1.25, -0.95), v3(0, 0, 1)); break;
    }
    /* frame the scene */
    double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY, zmin = INFINITY;
    mg_vec3 lo = v3(INFINITY, INFINITY, INFINITY), hi = v3(-INFINITY, -INFINITY, -INFINITY);
    for (size_t m = 0; m < n; m++)
        for (size_t i = 0; i < meshes[m].nv; i++) {
            mg_vec3 p = v3(meshes[m].v[3 * i], meshes[m].v[3 * i + 1], meshes[m].v[3 * i + 2]);
            double px = vdot(p, v.r), py = vdot(p, v.u);
            x0 = fmin(x0, px);
            x1 = fmax(x1, px);
            y0 = fmin(y0, py);
            y1 = fmax(y1, py);
            zmin = fmin(zmin, p.z);
            lo = v3(fmin(lo.x, p.x), fmin(lo.y, p.y), fmin(lo.z, p.z));
            hi = v3(fmax(hi.x, p.x), fmax(hi.y, p.y), fmax(hi.z, p.z));
        }
    if (!(x1 > x0))
        x0 = -1, x1 = 1, y0 = -1, y1 = 1, zmin = 0, lo = v3(-1, -1, -1), hi = v3(1, 1, 1);
    double scale = fmin(SW * 0.86 / fmax(x1 - x0, 1e-9), SH * 0.86 / fmax(y1 - y0, 1e-9));
    double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
    double px_world = 1.0 / scale;
    double diag = sqrt(vdot(vsub(hi, lo), vsub(hi, lo)));

    mg_status st = MG_OK;
    sv **sc = calloc(n ? n : 1, sizeof *sc);
    sv **lsc = calloc(n ? n : 1, sizeof *lsc);
    float **tn = calloc(n ? n : 1, sizeof *tn);
    raster r = {0};
    shadowmap sm = {0};
    if (!sc || !lsc || !tn)
        st = MG_ERR_NOMEM;
    for (size_t m = 0; m < n && st == MG_OK; m++) {
        sc[m] = malloc((meshes[m].nv ? meshes[m].nv : 1) * sizeof **sc);
        lsc[m] = malloc((meshes[m].nv ? meshes[m].nv : 1) * sizeof **lsc);
        tn[m] = malloc((meshes[m].nt ? meshes[m].nt : 1) * 3 * sizeof **tn);
        if (!sc[m] || !lsc[m] || !tn[m]) {
            st = MG_ERR_NOMEM;
            break;
        }
        for (size_t t = 0; t < meshes[m].nt; t++) {
            const double *A = meshes[m].v + 3 * meshes[m].t[3 * t], *B = meshes[m].v + 3 * meshes[m].t[3 * t + 1],
                         *C = meshes[m].v + 3 * meshes[m].t[3 * t + 2];
            mg_vec3 nn = vnorm(vcross(v3(B[0] - A[0], B[1] - A[1], B[2] - A[2]), v3(C[0] - A[0], C[1] - A[1], C[2] - A[2])));
            tn[m][3 * t] = (float)nn.x;
            tn[m][3 * t + 1] = (float)nn.y;
            tn[m][3 * t + 2] = (float)nn.z;
        }
    }
    if (st == MG_OK)
        st = raster_alloc(&r, SW, SH, true);
    /* light and its shadow map */
    mg_vec3 L = vnorm(v3(0.4, -0.85, 1.3));
    mg_vec3 Lfill = vnorm(v3(0.9, -0.2, 0.3));
    if (st == MG_OK) {
        sm.v = make_view(vscale(L, -1), fabs(L.z) > 0.99 ? v3(1, 0, 0) : v3(0, 0, 1));
        double a0 = INFINITY, a1 = -INFINITY, b0 = INFINITY, b1 = -INFINITY;
        for (int k = 0; k < 8; k++) {
            mg_vec3 c = v3((k & 1) ? hi.x : lo.x, (k & 2) ? hi.y : lo.y, (k & 4) ? hi.z : lo.z);
            a0 = fmin(a0, vdot(c, sm.v.r));
            a1 = fmax(a1, vdot(c, sm.v.r));
            b0 = fmin(b0, vdot(c, sm.v.u));
            b1 = fmax(b1, vdot(c, sm.v.u));
        }
        int SMN = 2048;
        sm.scale = SMN * 0.95 / fmax(fmax(a1 - a0, b1 - b0), 1e-9);
        sm.cx = 0.5 * (a0 + a1);
        sm.cy = 0.5 * (b0 + b1);
        sm.texel = 1.0 / sm.scale;
        st = raster_alloc(&sm.r, SMN, SMN, false);
        if (st == MG_OK) {
            project_all(meshes, n, &sm.v, sm.cx, sm.cy, sm.scale, SMN, SMN, lsc);
            raster_run(&sm.r, lsc, meshes, tn, n, false);
        }
    }
    if (st == MG_OK) {
        project_all(meshes, n, &v, cx, cy, scale, SW, SH, sc);
        raster_run(&r, sc, meshes, tn, n, true);
    }
    float *col = NULL;
    if (st == MG_OK) {
        col = malloc((size_t)SW * (size_t)SH * 3 * sizeof *col);
        out->rgb = malloc((size_t)W * (size_t)H * 3);
        if (!col || !out->rgb)
            st = MG_ERR_NOMEM;
    }
    if (st == MG_OK) {
        mg_vec3 Hh = vnorm(vsub(L, v.f));
        double bias = 2.5 * sm.texel;
        double ao_r = fmax(6.0 * ss, 0.025 * diag * scale);
        if (ao_r > 24.0 * ss)
            ao_r = 24.0 * ss;
        const double ao_range = 0.04 * diag;
#pragma omp parallel for schedule(dynamic, 8)
        for (int y = 0; y < SH; y++) {
            for (int x = 0; x < SW; x++) {
                size_t pi = (size_t)y * (size_t)SW + (size_t)x;
                double c[3];
                /* screen point in world at depth 0 */
                double wx = (x + 0.5 - SW * 0.5) / scale + cx, wy = (SH * 0.5 - (y + 0.5)) / scale + cy;
                mg_vec3 o0 = vadd(vscale(v.r, wx), vscale(v.u, wy));
                int id = r.id[pi];
                if (id < 0) {
                    double g = 0.955 - 0.05 * ((double)y / SH);
                    c[0] = g;
                    c[1] = g;
                    c[2] = g * 0.985;
                    if (v.f.z < -1e-6) {
                        double zg = zmin - 1e-3 * diag;
                        double t = (zg - vdot(o0, v3(0, 0, 1))) / v.f.z;
                        mg_vec3 gp = vadd(o0, vscale(v.f, t));
                        double lit = shadow_lit(&sm, gp, bias);
                        double k = 1 - 0.42 * (1 - lit);
                        for (int q = 0; q < 3; q++)
                            c[q] *= k;
                    }
                } else {
                    mg_vec3 nn = v3(r.nrm[3 * pi], r.nrm[3 * pi + 1], r.nrm[3 * pi + 2]);
                    mg_vec3 wp = vadd(o0, vscale(v.f, r.depth[pi]));
                    double ndl = vdot(nn, L);
                    double lit = ndl > 0 ? shadow_lit(&sm, vadd(wp, vscale(nn, 1.5 * sm.texel)), bias) : 0;
                    double diff = fmax(0, ndl) * lit;
                    double fill = fmax(0, vdot(nn, Lfill));
                    double spec = ndl > 0 ? pow(fmax(0, vdot(nn, Hh)), 48) * lit : 0;
                    /* screen-space ambient occlusion: nearer neighbours occlude */
                    int occ = 0, tot = 0;
                    for (int k = 0; k < 16; k++) {
                        double ang = k * 2.399963229728653, rad = ao_r * sqrt((k + 0.5) / 16.0);
                        int sx = x + (int)lround(rad * cos(ang)), sy = y + (int)lround(rad * sin(ang));
                        if (sx < 0 || sy < 0 || sx >= SW || sy >= SH)
                            continue;
                        size_t qi = (size_t)sy * (size_t)SW + (size_t)sx;
                        tot++;
                        double dd = r.depth[pi] - r.depth[qi];
                        if (r.id[qi] >= 0 && dd > 0.004 * diag && dd < ao_range)
                            occ++;
                    }
                    double ao = tot ? 1 - 0.55 * occ / tot : 1;
                    double base[3];
                    mg_part_color(colors ? colors[id] : (size_t)id, base);
                    for (int q = 0; q < 3; q++)
                        c[q] = base[q] * (0.42 * ao + 0.55 * diff + 0.22 * fill * ao) + 0.14 * spec;
                }
                col[3 * pi] = (float)c[0];
                col[3 * pi + 1] = (float)c[1];
                col[3 * pi + 2] = (float)c[2];
            }
        }
        /* outlines: silhouettes (id change), creases (normal change), depth steps */
        const double crease = cos(28.0 * MG_PI / 180.0);
#pragma omp parallel for schedule(dynamic, 8)
        for (int y = 0; y < H; y++) {
            for (int x = 0; x < W; x++) {
                double acc[3] = {0, 0, 0};
                for (int j = 0; j < ss; j++)
                    for (int i = 0; i < ss; i++) {
                        int X = x * ss + i, Y = y * ss + j;
                        size_t pi = (size_t)Y * (size_t)SW + (size_t)X;
                        bool edge = false;
                        const int nb[4][2] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};
                        for (int k = 0; k < 4 && !edge; k++) {
                            int X2 = X + nb[k][0], Y2 = Y + nb[k][1];
                            if (X2 < 0 || Y2 < 0 || X2 >= SW || Y2 >= SH)
                                continue;
                            size_t qi = (size_t)Y2 * (size_t)SW + (size_t)X2;
                            if (r.id[pi] != r.id[qi]) {
                                edge = true;
                            } else if (r.id[pi] >= 0) {
                                double dn = r.nrm[3 * pi] * r.nrm[3 * qi] + r.nrm[3 * pi + 1] * r.nrm[3 * qi + 1] +
                                            r.nrm[3 * pi + 2] * r.nrm[3 * qi + 2];
                                if (dn < crease)
                                    edge = true;
                                int X3 = X - nb[k][0], Y3 = Y - nb[k][1];
                                if (!edge && X3 >= 0 && Y3 >= 0 && X3 < SW && Y3 < SH) {
                                    size_t ri = (size_t)Y3 * (size_t)SW + (size_t)X3;
                                    if (r.id[ri] == r.id[pi]) {
                                        double lap = r.depth[qi] + r.depth[ri] - 2 * r.depth[pi];
                                        if (fabs(lap) > 3 * px_world)
                                            edge = true;
                                    }
                                }
                            }
                        }
                        for (int q = 0; q < 3; q++) {
                            double cc = col[3 * pi + (size_t)q];
                            acc[q] += edge ? 0.13 + 0.1 * cc : cc;
                        }
                    }
                for (int q = 0; q < 3; q++) {
                    double cc = acc[q] / (ss * ss);
                    cc = cc < 0 ? 0 : cc > 1 ? 1 : cc;
                    out->rgb[((size_t)y * (size_t)W + (size_t)x) * 3 + (size_t)q] = (unsigned char)lround(cc * 255);
                }
            }
        }
        out->w = W;
        out->h = H;
    }
    free(col);
    raster_free(&r);
    raster_free(&sm.r);
    for (size_t m = 0; m < n; m++) {
        if (sc)
            free(sc[m]);
        if (lsc)
            free(lsc[m]);
        if (tn)
            free(tn[m]);
    }
    free(sc);
    free(lsc);
    free(tn);
    if (st != MG_OK) {
        mg_image_free(out);
        return mg_fail(err, st, NULL, 0, 0, "out of memory (render)");
    }
    return MG_OK;
}

mg_status mg_render_eval(const mg_eval *s, const mg_render_opts *o, mg_image *out, mg_error *err)
{
    memset(out, 0, sizeof *out);
    size_t n = s->nparts;
    mg_mesh *meshes = calloc(n ? n : 1, sizeof *meshes);
    size_t *colors = calloc(n ? n : 1, sizeof *colors);
    mg_vec3 *off = calloc(n ? n : 1, sizeof *off);
    if (!meshes || !colors || !off) {
        free(meshes);
        free(colors);
        free(off);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    if (o && o->exploded)
        mg_eval_explode_offsets(s, o->explode_scale > 0 ? o->explode_scale : 1.0, off);
    mg_mesh_opts mo = o ? o->mesh : (mg_mesh_opts){0};
    if (mo.resolution == 0 && mo.cell == 0 && mo.tolerance == 0)
        mo.tolerance = 0.03;
    mg_status st = MG_OK;
    for (size_t i = 0; i < n && st == MG_OK; i++) {
        st = mg_eval_part_mesh(&s->parts[i], &mo, &meshes[i], NULL, err);
        colors[i] = i;
        for (size_t k = 0; st == MG_OK && k < meshes[i].nv; k++) {
            meshes[i].v[3 * k] += off[i].x;
            meshes[i].v[3 * k + 1] += off[i].y;
            meshes[i].v[3 * k + 2] += off[i].z;
        }
    }
    if (st == MG_OK)
        st = mg_render_meshes(meshes, colors, n, o, out, err);
    for (size_t i = 0; i < n; i++)
        mg_mesh_free(&meshes[i]);
    free(meshes);
    free(colors);
    free(off);
    return st;
}

mg_render_opts mg_render_opts_default(void)
{
    return (mg_render_opts){.view = MG_VIEW_ISO, .width = 960, .height = 720, .explode_scale = 1, .supersample = 2};
}
