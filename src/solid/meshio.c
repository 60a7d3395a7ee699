/* Mesh measures, validation and writers (binary STL, OBJ, 3MF). */
#include "migumi/solid.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zip.h>

static void tri_pts(const mg_mesh *m, size_t t, mg_vec3 p[3])
{
    for (int k = 0; k < 3; k++) {
        const double *v = m->v + 3 * (size_t)m->t[3 * t + (size_t)k];
        p[k] = (mg_vec3){v[0], v[1], v[2]};
    }
}

static mg_vec3 tri_cross(const mg_vec3 p[3])
{
    mg_vec3 a = {p[1].x - p[0].x, p[1].y - p[0].y, p[1].z - p[0].z};
    mg_vec3 b = {p[2].x - p[0].x, p[2].y - p[0].y, p[2].z - p[0].z};
    return (mg_vec3){a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

double mg_mesh_volume(const mg_mesh *m)
{
    double v = 0;
    for (size_t t = 0; t < m->nt; t++) {
        mg_vec3 p[3];
        tri_pts(m, t, p);
        mg_vec3 c = {p[1].y * p[2].z - p[1].z * p[2].y, p[1].z * p[2].x - p[1].x * p[2].z,
                     p[1].x * p[2].y - p[1].y * p[2].x};
        v += p[0].x * c.x + p[0].y * c.y + p[0].z * c.z;
    }
    return v / 6.0;
}

double mg_mesh_area(const mg_mesh *m)
{
    double a = 0;
    for (size_t t = 0; t < m->nt; t++) {
        mg_vec3 p[3];
        tri_pts(m, t, p);
        mg_vec3 c = tri_cross(p);
        a += 0.5 * sqrt(c.x * c.x + c.y * c.y + c.z * c.z);
    }
    return a;
}

typedef struct dedge { uint64_t key; int dir; } dedge;
static int dedge_cmp(const void *a, const void *b)
{
    const dedge *x = a, *y = b;
    if (x->key != y->key)
        return x->key < y->key ? -1 : 1;
    return x->dir - y->dir;
}

void mg_mesh_validate(const mg_mesh *m, mg_mesh_check *out)
{
    memset(out, 0, sizeof *out);
    size_t ne = m->nt * 3;
    dedge *e = malloc((ne ? ne : 1) * sizeof *e);
    if (!e)
        return;
    for (size_t t = 0; t < m->nt; t++) {
        for (int k = 0; k < 3; k++) {
            uint64_t a = m->t[3 * t + (size_t)k], b = m->t[3 * t + (size_t)((k + 1) % 3)];
            e[3 * t + (size_t)k] = (dedge){(a < b ? a : b) * (uint64_t)m->nv + (a < b ? b : a), a < b ? 0 : 1};
        }
        mg_vec3 p[3];
        tri_pts(m, t, p);
        mg_vec3 c = tri_cross(p);
        double a2 = sqrt(c.x * c.x + c.y * c.y + c.z * c.z);
        uint32_t i0 = m->t[3 * t], i1 = m->t[3 * t + 1], i2 = m->t[3 * t + 2];
        bool deg = i0 == i1 || i1 == i2 || i0 == i2 || !(a2 > 1e-12);
        float f[3][3];
        for (int k = 0; k < 3; k++) {
            f[k][0] = (float)p[k].x;
            f[k][1] = (float)p[k].y;
            f[k][2] = (float)p[k].z;
        }
        for (int k = 0; k < 3 && !deg; k++) {
            const float *x = f[k], *y = f[(k + 1) % 3];
            if (x[0] == y[0] && x[1] == y[1] && x[2] == y[2])
                deg = true;
        }
        if (deg)
            out->degenerate++;
    }
    qsort(e, ne, sizeof *e, dedge_cmp);
    for (size_t i = 0; i < ne;) {
        size_t j = i;
        while (j < ne && e[j].key == e[i].key)
            j++;
        size_t cnt = j - i;
        out->edges++;
        if (cnt == 1)
            out->boundary_edges++;
        else if (cnt > 2)
            out->nonmanifold_edges++;
        else if (e[i].dir == e[i + 1].dir)
            out->misoriented_edges++;
        i = j;
    }
    free(e);
    out->volume = mg_mesh_volume(m);
    out->ok = m->nt > 0 && out->boundary_edges == 0 && out->nonmanifold_edges == 0 &&
              out->misoriented_edges == 0 && out->degenerate == 0 && out->volume > 0;
}

/* ---- STL ---- */
static void put_u32(unsigned char *p, uint32_t v)
{
    p[0] = (unsigned char)(v & 0xffu);
    p[1] = (unsigned char)((v >> 8) & 0xffu);
    p[2] = (unsigned char)((v >> 16) & 0xffu);
    p[3] = (unsigned char)((v >> 24) & 0xffu);
}
static void put_f32(unsigned char *p, double d)
{
    float f = (float)d;
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    put_u32(p, u);
}

mg_status mg_mesh_write_stl(const mg_mesh *m, const char *name, const char *path, mg_error *err)
{
    if (m->nt > UINT32_MAX)
        return mg_fail(err, MG_ERR_UNSUPPORTED, path, 0, 0, "too many triangles for STL");
    size_t len = 84 + 50 * m->nt;
    unsigned char *buf = calloc(1, len);
    if (!buf)
        return mg_fail(err, MG_ERR_NOMEM, path, 0, 0, "out of memory");
    char hdr[81];
    snprintf(hdr, sizeof hdr, "migumi binary STL, millimetres: %s", name ? name : "part");
    memcpy(buf, hdr, strlen(hdr));
    put_u32(buf + 80, (uint32_t)m->nt);
    for (size_t t = 0; t < m->nt; t++) {
        unsigned char *r = buf + 84 + 50 * t;
        mg_vec3 p[3];
        tri_pts(m, t, p);
        mg_vec3 c = tri_cross(p);
        double l = sqrt(c.x * c.x + c.y * c.y + c.z * c.z);
        if (l > 0)
            c = (mg_vec3){c.x / l, c.y / l, c.z / l};
        else
            c = (mg_vec3){0, 0, 1};
        put_f32(r, c.x);
        put_f32(r + 4, c.y);
        put_f32(r + 8, c.z);
        for (int k = 0; k < 3; k++) {
            put_f32(r + 12 + 12 * k, p[k].x);
            put_f32(r + 16 + 12 * k, p[k].y);
            put_f32(r + 20 + 12 * k, p[k].z);
        }
    }
    mg_status st = mg_write_file_atomic(path, buf, len, err);
    free(buf);
    return st;
}

mg_status mg_mesh_write_obj(const mg_mesh *m, const char *name, const char *path, mg_error *err)
{
    mg_buf b = {0};
    mg_buf_printf(&b, "# migumi %s OBJ, millimetres\no %s\n", mg_version(), name ? name : "part");
    for (size_t i = 0; i < m->nv; i++)
        mg_buf_printf(&b, "v %.10g %.10g %.10g\n", m->v[3 * i], m->v[3 * i + 1], m->v[3 * i + 2]);
    for (size_t t = 0; t < m->nt; t++)
        mg_buf_printf(&b, "f %u %u %u\n", m->t[3 * t] + 1, m->t[3 * t + 1] + 1, m->t[3 * t + 2] + 1);
    if (b.failed) {
        mg_buf_free(&b);
        return mg_fail(err, MG_ERR_NOMEM, path, 0, 0, "out of memory");
    }
    mg_status st = mg_write_file_atomic(path, b.data, b.len, err);
    mg_buf_free(&b);
    return st;
}

static void xml_escape(mg_buf *b, const char *s)
{
    for (; s && *s; s++) {
        switch (*s) {
        case '&': mg_buf_printf(b, "&amp;"); break;
        case '<': mg_buf_printf(b, "&lt;"); break;
        case '>': mg_buf_printf(b, "&gt;"); break;
        case '"': mg_buf_printf(b, "&quot;"); break;
        case '\'': mg_buf_printf(b, "&apos;"); break;
        default: mg_buf_append(b, s, 1);
        }
    }
}

static const char CT_XML[] =
    "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    "<Types xmlns=\"http://schemas.openxmlformats.org/package/2006/content-types\">"
    "<Default Extension=\"rels\" ContentType=\"application/vnd.openxmlformats-package.relationships+xml\"/>"
    "<Default Extension=\"model\" ContentType=\"application/vnd.ms-package.3dmanufacturing-3dmodel+xml\"/>"
    "</Types>\n";
static const char RELS_XML[] =
    "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    "<Relationships xmlns=\"http://schemas.openxmlformats.org/package/2006/relationships\">"
    "<Relationship Target=\"/3D/3dmodel.model\" Id=\"rel0\" "
    "Type=\"http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel\"/>"
    "</Relationships>\n";

/* DOS date fields: (year - 1980) << 9 | month << 5 | day. */
#define DOS_1980_01_01 ((0 << 9) | (1 << 5) | 1)

/* Read the whole of a closed in-memory zip source into *out. */
static mg_status zip_source_bytes(zip_source_t *src, mg_buf *out, const char *path, mg_error *err)
{
    zip_stat_t zs;
    if (zip_source_open(src) < 0)
        return mg_fail(err, MG_ERR_IO, path, 0, 0, "cannot read the 3MF archive back from memory");
    mg_status st = MG_OK;
    if (zip_source_stat(src, &zs) < 0 || !(zs.valid & ZIP_STAT_SIZE)) {
        st = mg_fail(err, MG_ERR_IO, path, 0, 0, "cannot size the 3MF archive");
    } else {
        char chunk[65536];
        zip_int64_t n;
        while ((n = zip_source_read(src, chunk, sizeof chunk)) > 0)
            mg_buf_append(out, chunk, (size_t)n);
        if (n < 0 || out->failed || out->len != zs.size)
            st = mg_fail(err, MG_ERR_IO, path, 0, 0, "cannot read the 3MF archive back from memory");
    }
    zip_source_close(src);
    return st;
}

/* The 3MF package of model: built in memory with fixed entry times (1980-01-01 00:00, the
 * zip epoch, as DOS fields so that no time zone enters), so the bytes depend only on the
 * meshes; then written atomically. */
static mg_status zip_to_file(const mg_buf *model, const char *path, mg_error *err)
{
    zip_error_t ze;
    zip_error_init(&ze);
    zip_source_t *src = zip_source_buffer_create(NULL, 0, 0, &ze);
    zip_t *za = src ? zip_open_from_source(src, ZIP_TRUNCATE, &ze) : NULL;
    if (!za) {
        if (src)
            zip_source_free(src);
        zip_error_fini(&ze);
        return mg_fail(err, MG_ERR_NOMEM, path, 0, 0, "cannot create the 3MF archive in memory");
    }
    zip_error_fini(&ze);
    zip_source_keep(src);
    struct { const char *name; const void *data; size_t len; } ents[3] = {
        {"[Content_Types].xml", CT_XML, sizeof CT_XML - 1},
        {"_rels/.rels", RELS_XML, sizeof RELS_XML - 1},
        {"3D/3dmodel.model", model->data, model->len}};
    mg_status st = MG_OK;
    for (int i = 0; i < 3 && st == MG_OK; i++) {
        zip_source_t *e = zip_source_buffer(za, ents[i].data, ents[i].len, 0);
        zip_int64_t idx = e ? zip_file_add(za, ents[i].name, e, ZIP_FL_OVERWRITE | ZIP_FL_ENC_UTF_8) : -1;
        if (idx < 0 && e)
            zip_source_free(e);
        if (idx < 0 || zip_file_set_dostime(za, (zip_uint64_t)idx, 0, DOS_1980_01_01, 0) < 0)
            st = mg_fail(err, MG_ERR_IO, path, 0, 0, "cannot add %s to 3MF: %s", ents[i].name,
                         zip_strerror(za));
    }
    if (st == MG_OK && zip_close(za) < 0)
        st = mg_fail(err, MG_ERR_IO, path, 0, 0, "cannot build 3MF: %s", zip_strerror(za));
    if (st != MG_OK)
        zip_discard(za);
    mg_buf bytes = {0};
    if (st == MG_OK)
        st = zip_source_bytes(src, &bytes, path, err);
    if (st == MG_OK)
        st = mg_write_file_atomic(path, bytes.data, bytes.len, err);
    mg_buf_free(&bytes);
    zip_source_free(src);
    return st;
}

mg_status mg_mesh_write_3mf(const mg_mesh *const *meshes, const char *const *names, size_t n,
                            const char *path, mg_error *err)
{
    mg_buf b = {0};
    mg_buf_printf(&b, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
                      "<model unit=\"millimeter\" xml:lang=\"en-US\" "
                      "xmlns=\"http://schemas.microsoft.com/3dmanufacturing/core/2015/02\">\n"
                      " <metadata name=\"Application\">migumi %s</metadata>\n <resources>\n",
                  mg_version());
    for (size_t i = 0; i < n; i++) {
        const mg_mesh *m = meshes[i];
        mg_buf_printf(&b, "  <object id=\"%zu\" name=\"", i + 1);
        xml_escape(&b, names[i]);
        mg_buf_printf(&b, "\" type=\"model\">\n   <mesh>\n    <vertices>\n");
        for (size_t v = 0; v < m->nv; v++)
            mg_buf_printf(&b, "     <vertex x=\"%.9g\" y=\"%.9g\" z=\"%.9g\"/>\n", m->v[3 * v],
                          m->v[3 * v + 1], m->v[3 * v + 2]);
        mg_buf_printf(&b, "    </vertices>\n    <triangles>\n");
        for (size_t t = 0; t < m->nt; t++)
            mg_buf_printf(&b, "     <triangle v1=\"%u\" v2=\"%u\" v3=\"%u\"/>\n", m->t[3 * t],
                          m->t[3 * t + 1], m->t[3 * t + 2]);
        mg_buf_printf(&b, "    </triangles>\n   </mesh>\n  </object>\n");
    }
    mg_buf_printf(&b, " </resources>\n <build>\n");
    for (size_t i = 0; i < n; i++)
        mg_buf_printf(&b, "  <item objectid=\"%zu\"/>\n", i + 1);
    mg_buf_printf(&b, " </build>\n</model>\n");
    if (b.failed) {
        mg_buf_free(&b);
        return mg_fail(err, MG_ERR_NOMEM, path, 0, 0, "out of memory");
    }
    mg_status st = zip_to_file(&b, path, err);
    mg_buf_free(&b);
    return st;
}
