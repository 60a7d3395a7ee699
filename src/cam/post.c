/* cam posts: GRBL 1.1 (default), LinuxCNC (RS274/NGC) and ShopBot OpenSBP.
 *
 * Fixed precision: coordinates and arc offsets in mm with 4 decimals, feeds in mm/min
 * with 1 decimal (OpenSBP: mm/s, 3 decimals), the header's frame with 6 decimals.
 * Arc offsets I, J (G91.1) are taken from the printed start point to the exact centre,
 * so start and end radii agree to about 1e-4 mm, well inside GRBL's 0.005 mm check. */
#include "migumi/cam.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static double round4(double v)
{
    double r = round(v * 1e4) / 1e4;
    return r == 0 ? 0 : r; /* no "-0.0000" */
}

static double round6(double v)
{
    double r = round(v * 1e6) / 1e6;
    return r == 0 ? 0 : r;
}

static void put_comment(mg_buf *b, mg_cam_post post, const char *text)
{
    if (post == MG_POST_OPENSBP)
        mg_buf_append(b, "'", 1);
    else
        mg_buf_append(b, "(", 1);
    for (const char *c = text; *c; c++) {
        char ch = *c == '(' ? '[' : *c == ')' ? ']' : (*c == '\n' || *c == '\r') ? ' ' : *c;
        mg_buf_append(b, &ch, 1);
    }
    mg_buf_printf(b, "%s\n", post == MG_POST_OPENSBP ? "" : ")");
}

static void setup_line(mg_buf *b, mg_cam_post post, const mg_cam_frame_info *fi)
{
    const mg_frame *f = &fi->frame;
    char name[256];
    size_t k = 0;
    for (const char *c = fi->part; *c && k + 1 < sizeof name; c++)
        name[k++] = (*c == ' ' || *c == '(' || *c == ')' || *c == '=') ? '_' : *c;
    name[k] = '\0';
    mg_buf_printf(b, "%s(migumi-setup part=%s setup=%d origin=%.6f,%.6f,%.6f u=%.6f,%.6f,%.6f v=%.6f,%.6f,%.6f "
                     "n=%.6f,%.6f,%.6f radius=%.6f)\n",
                  post == MG_POST_OPENSBP ? "'" : "", name, fi->setup, round6(f->origin.x), round6(f->origin.y),
                  round6(f->origin.z), round6(f->u.x), round6(f->u.y), round6(f->u.z), round6(f->v.x),
                  round6(f->v.y), round6(f->v.z), round6(f->n.x), round6(f->n.y), round6(f->n.z),
                  round6(fi->radius));
}

/* ---- RS274 (GRBL, LinuxCNC) ---- */
static void ngc_moves(mg_buf *b, const mg_cam_path *p, mg_vec3 q)
{
    double feed = -1;
    for (size_t i = 0; i < p->n; i++) {
        const mg_cam_move *m = &p->m[i];
        mg_vec3 e = {round4(m->p.x), round4(m->p.y), round4(m->p.z)};
        const char *g = m->kind == MG_MOVE_RAPID ? "G0" : m->kind == MG_MOVE_LINE ? "G1" : m->ccw ? "G3" : "G2";
        mg_buf_printf(b, "%s", g);
        bool arc = m->kind == MG_MOVE_ARC;
        if (e.x != q.x || arc)
            mg_buf_printf(b, " X%.4f", e.x);
        if (e.y != q.y || arc)
            mg_buf_printf(b, " Y%.4f", e.y);
        if (e.z != q.z)
            mg_buf_printf(b, " Z%.4f", e.z);
        if (arc)
            mg_buf_printf(b, " I%.4f J%.4f", round4(m->c.x - q.x), round4(m->c.y - q.y));
        if (m->kind != MG_MOVE_RAPID && m->feed != feed) {
            feed = m->feed;
            mg_buf_printf(b, " F%.1f", feed);
        }
        mg_buf_append(b, "\n", 1);
        q = e;
    }
}

/* ---- OpenSBP: M3/J3 moves, CG arcs in the plane, helical arcs as chords ---- */
static void sbp_moves(mg_buf *b, const mg_cam_path *p, mg_vec3 q)
{
    double feed = -1;
    for (size_t i = 0; i < p->n; i++) {
        const mg_cam_move *m = &p->m[i];
        mg_vec3 e = {round4(m->p.x), round4(m->p.y), round4(m->p.z)};
        if (m->kind != MG_MOVE_RAPID && m->feed != feed) {
            feed = m->feed;
            mg_buf_printf(b, "MS,%.3f,%.3f\n", feed / 60, feed / 60);
        }
        if (m->kind == MG_MOVE_RAPID) {
            mg_buf_printf(b, "J3,%.4f,%.4f,%.4f\n", e.x, e.y, e.z);
        } else if (m->kind == MG_MOVE_LINE) {
            mg_buf_printf(b, "M3,%.4f,%.4f,%.4f\n", e.x, e.y, e.z);
        } else if (e.z == q.z) {
            mg_buf_printf(b, "CG,,%.4f,%.4f,%.4f,%.4f,T,%d\n", e.x, e.y, round4(m->c.x - q.x),
                          round4(m->c.y - q.y), m->ccw ? -1 : 1);
        } else {
            /* A helical ramp: chords of at most 5 degrees. */
            double r = hypot(q.x - m->c.x, q.y - m->c.y);
            double a0 = atan2(q.y - m->c.y, q.x - m->c.x), a1 = atan2(e.y - m->c.y, e.x - m->c.x);
            double sw = m->ccw ? a1 - a0 : a0 - a1;
            while (sw <= 1e-12)
                sw += 2 * MG_PI;
            int k = (int)ceil(sw / (5 * MG_PI / 180));
            for (int s = 1; s <= k; s++) {
                double a = a0 + (m->ccw ? 1 : -1) * sw * s / k;
                mg_vec3 c = s == k ? e : (mg_vec3){m->c.x + r * cos(a), m->c.y + r * sin(a), q.z + (e.z - q.z) * s / k};
                mg_buf_printf(b, "M3,%.4f,%.4f,%.4f\n", round4(c.x), round4(c.y), round4(c.z));
            }
        }
        q = e;
    }
}

mg_status mg_cam_post_write(mg_cam_post post, const mg_cam_frame_info *fi, const char *const *comments,
                            size_t ncomments, const mg_cam_tool *tool, const mg_cam_path *path, double safe_height,
                            mg_buf *out, mg_error *err)
{
    for (size_t i = 0; i < ncomments; i++)
        put_comment(out, post, comments[i]);
    setup_line(out, post, fi);
    mg_vec3 q = {round4(path->start.x), round4(path->start.y), round4(safe_height)};
    double zs = round4(safe_height);
    if (post == MG_POST_OPENSBP) {
        mg_buf_printf(out, "SA\nTR,%.0f\nC6\nJZ,%.4f\n", tool->rpm, zs);
        sbp_moves(out, path, q);
        mg_buf_printf(out, "J3,,,%.4f\nC7\nEND\n", zs);
    } else {
        mg_buf_printf(out, "G21 G90 G17 G94\nG91.1\nG54\nM3 S%.0f\nG0 Z%.4f\n", tool->rpm, zs);
        q.x = q.y = NAN; /* the first move names X and Y */
        ngc_moves(out, path, q);
        mg_buf_printf(out, "G0 Z%.4f\nM5\n%s\n", zs, post == MG_POST_LINUXCNC ? "M2" : "M30");
    }
    if (out->failed)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    return MG_OK;
}
