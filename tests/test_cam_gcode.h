/* A small G-code reader for the cam tests, independent of the posts: G0-G3 with X Y Z
 * I J F (G91.1 offsets), modal setup words, M words, parenthesised comments, and the
 * (migumi-setup ...) line. Include after cmocka. */
#ifndef MG_TEST_CAM_GCODE_H
#define MG_TEST_CAM_GCODE_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct gmove { int g; double x, y, z, i, j, f; double x0, y0, z0; } gmove;
typedef struct gprog { gmove *m; size_t n; bool g91_1, g21, g90, m3, m5, end; } gprog;

static inline void read_gcode(const char *text, gprog *out)
{
    *out = (gprog){0};
    size_t cap = 1024;
    out->m = malloc(cap * sizeof *out->m);
    double x = 0, y = 0, z = 0, f = 0;
    const char *p = text;
    while (*p) {
        const char *e = strchr(p, '\n');
        size_t len = e ? (size_t)(e - p) : strlen(p);
        char line[512];
        assert_true(len < sizeof line);
        size_t k = 0;
        int depth = 0;
        for (size_t c = 0; c < len; c++) { /* strip comments */
            if (p[c] == '(')
                depth++;
            else if (p[c] == ')')
                depth--;
            else if (!depth)
                line[k++] = p[c];
        }
        line[k] = '\0';
        int g = -1;
        double nx = x, ny = y, nz = z, ni = 0, nj = 0;
        for (char *t = strtok(line, " "); t; t = strtok(NULL, " ")) {
            double v = atof(t + 1);
            switch (t[0]) {
            case 'G':
                if (strcmp(t, "G91.1") == 0)
                    out->g91_1 = true;
                else if (v <= 3)
                    g = (int)v;
                else if (v == 21)
                    out->g21 = true;
                else if (v == 90)
                    out->g90 = true;
                break;
            case 'X': nx = v; break;
            case 'Y': ny = v; break;
            case 'Z': nz = v; break;
            case 'I': ni = v; break;
            case 'J': nj = v; break;
            case 'F': f = v; break;
            case 'M':
                if (v == 3) out->m3 = true;
                if (v == 5) out->m5 = true;
                if (v == 30 || v == 2) out->end = true;
                break;
            default: break;
            }
        }
        if (g >= 0) {
            if (out->n == cap)
                out->m = realloc(out->m, (cap *= 2) * sizeof *out->m);
            out->m[out->n++] = (gmove){g, nx, ny, nz, ni, nj, f, x, y, z};
            x = nx;
            y = ny;
            z = nz;
        }
        p += len + (e ? 1 : 0);
    }
}

/* Points along a move (including its end). */
static inline size_t move_points(const gmove *m, double (*pts)[3], size_t cap)
{
    size_t n = 0;
    int steps = 16;
    double cx = m->x0 + m->i, cy = m->y0 + m->j;
    double r0 = hypot(m->x0 - cx, m->y0 - cy);
    double a0 = atan2(m->y0 - cy, m->x0 - cx), a1 = atan2(m->y - cy, m->x - cx);
    double sw = m->g == 3 ? a1 - a0 : a0 - a1;
    while (sw <= 1e-12)
        sw += 2 * MG_PI;
    for (int s = 1; s <= steps && n < cap; s++) {
        double t = (double)s / steps;
        if (m->g >= 2) {
            double a = a0 + (m->g == 3 ? 1 : -1) * sw * t;
            pts[n][0] = cx + r0 * cos(a);
            pts[n][1] = cy + r0 * sin(a);
        } else {
            pts[n][0] = m->x0 + (m->x - m->x0) * t;
            pts[n][1] = m->y0 + (m->y - m->y0) * t;
        }
        pts[n][2] = m->z0 + (m->z - m->z0) * t;
        n++;
    }
    return n;
}

/* The (migumi-setup ...) line: false when absent or malformed. */
typedef struct gsetup { char part[128]; int setup; double o[3], u[3], v[3], n[3], radius; } gsetup;
static inline bool read_setup_line(const char *text, gsetup *g)
{
    const char *p = strstr(text, "(migumi-setup part=");
    if (!p)
        return false;
    return sscanf(p, "(migumi-setup part=%127s setup=%d origin=%lf,%lf,%lf u=%lf,%lf,%lf v=%lf,%lf,%lf "
                     "n=%lf,%lf,%lf radius=%lf)",
                  g->part, &g->setup, &g->o[0], &g->o[1], &g->o[2], &g->u[0], &g->u[1], &g->u[2], &g->v[0],
                  &g->v[1], &g->v[2], &g->n[0], &g->n[1], &g->n[2], &g->radius) == 15;
}

#endif
