/* Move geometry and setups: points along lines and helical arcs, the setup comment. */
#include "gc_internal.h"

#include "migumi/vec.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void plane_axes(mg_gc_plane p, int ax[3])
{
    static const int t[3][3] = {{0, 1, 2}, {2, 0, 1}, {1, 2, 0}};
    for (int k = 0; k < 3; k++)
        ax[k] = t[p][k];
}

mg_vec3 mg_gc_move_point(const mg_gc_move *m, double f)
{
    if (!m->arc)
        return mg_v3_add(m->a, mg_v3_scale(mg_v3_sub(m->b, m->a), f));
    int ax[3];
    plane_axes(m->plane, ax);
    double th = m->a0 + f * m->sweep;
    mg_vec3 p = m->c;
    mg_v3_set(&p, ax[0], mg_v3_get(m->c, ax[0]) + m->radius * cos(th));
    mg_v3_set(&p, ax[1], mg_v3_get(m->c, ax[1]) + m->radius * sin(th));
    double za = mg_v3_get(m->a, ax[2]), zb = mg_v3_get(m->b, ax[2]);
    mg_v3_set(&p, ax[2], za + f * (zb - za));
    return p;
}

double mg_gc_move_length(const mg_gc_move *m)
{
    if (!m->arc)
        return mg_v3_len(mg_v3_sub(m->b, m->a));
    int ax[3];
    plane_axes(m->plane, ax);
    double h = mg_v3_get(m->b, ax[2]) - mg_v3_get(m->a, ax[2]);
    return hypot(m->radius * m->sweep, h);
}

mg_gc_setup mg_gc_setup_identity(void)
{
    mg_gc_setup s;
    memset(&s, 0, sizeof s);
    s.u = mg_v3(1, 0, 0);
    s.v = mg_v3(0, 1, 0);
    s.n = mg_v3(0, 0, 1);
    s.tool_radius = s.flute = s.plunge_feed = NAN;
    return s;
}

mg_vec3 mg_gc_setup_to_part(const mg_gc_setup *s, mg_vec3 m)
{
    return mg_v3_add(s->origin, mg_v3_add(mg_v3_scale(s->u, m.x),
                                          mg_v3_add(mg_v3_scale(s->v, m.y), mg_v3_scale(s->n, m.z))));
}

mg_vec3 mg_gc_setup_dir_to_machine(const mg_gc_setup *s, mg_vec3 d)
{
    return mg_v3(mg_v3_dot(d, s->u), mg_v3_dot(d, s->v), mg_v3_dot(d, s->n));
}

mg_vec3 mg_gc_setup_to_machine(const mg_gc_setup *s, mg_vec3 p)
{
    return mg_gc_setup_dir_to_machine(s, mg_v3_sub(p, s->origin));
}

static bool parse_num(const char *s, double *out)
{
    char *end = NULL;
    if (!*s)
        return false;
    double v = strtod(s, &end);
    if (end == s || *end || !isfinite(v) || fabs(v) > 1e9)
        return false;
    *out = v;
    return true;
}

static bool parse_vec(const char *s, mg_vec3 *out)
{
    char buf[256];
    snprintf(buf, sizeof buf, "%s", s);
    double v[3];
    char *p = buf;
    for (int k = 0; k < 3; k++) {
        char *c = strchr(p, ',');
        if ((k < 2) != (c != NULL))
            return false;
        if (c)
            *c = '\0';
        if (!parse_num(p, &v[k]))
            return false;
        p = c ? c + 1 : p;
    }
    *out = mg_v3(v[0], v[1], v[2]);
    return true;
}

/* One key=value of the setup comment. */
static mg_status setup_key(const char *key, const char *val, mg_gc_setup *s, unsigned *seen, const char *file,
                           int line, int col, mg_error *err)
{
    static const char *const keys[] = {"part", "setup", "origin", "u", "v", "n", "r", "flute", "plunge"};
    int k = -1;
    for (int i = 0; i < 9; i++)
        if (!strcmp(key, keys[i]))
            k = i;
    if (!strcmp(key, "radius")) /* the spelling migumi cam writes */
        k = 6;
    if (k < 0)
        return mg_fail(err, MG_ERR_INPUT, file, line, col,
                       "unknown setup key '%s' (part, setup, origin, u, v, n, r or radius, flute, plunge)", key);
    if (*seen & (1u << k))
        return mg_fail(err, MG_ERR_INPUT, file, line, col, "setup key '%s' given twice%s", key,
                       k == 6 ? " (r and radius are one key)" : "");
    *seen |= 1u << k;
    bool ok = true;
    double x = 0;
    switch (k) {
    case 0:
        ok = strlen(val) < sizeof s->part && *val;
        if (ok)
            memcpy(s->part, val, strlen(val) + 1);
        break;
    case 1:
        ok = strlen(val) < sizeof s->name && *val;
        if (ok)
            memcpy(s->name, val, strlen(val) + 1);
        break;
    case 2: ok = parse_vec(val, &s->origin); break;
    case 3: ok = parse_vec(val, &s->u); break;
    case 4: ok = parse_vec(val, &s->v); break;
    case 5: ok = parse_vec(val, &s->n); break;
    default:
        ok = parse_num(val, &x) && x > 0 && (k != 6 || x <= 1000);
        if (k == 6)
            s->tool_radius = x;
        else if (k == 7)
            s->flute = x;
        else
            s->plunge_feed = x;
    }
    if (!ok)
        return mg_fail(err, MG_ERR_INPUT, file, line, col, "setup key '%s': bad value '%s'%s", key, val,
                       k >= 2 && k <= 5 ? " (expected X,Y,Z)" : k == 6 ? " (expected a radius in (0, 1000] mm)" : k > 6 ? " (expected a positive number)" : "");
    return MG_OK;
}

static mg_status setup_check(mg_gc_setup *s, unsigned seen, const char *file, int line, int col, mg_error *err)
{
    if ((seen & 0x1c) != 0x1c)
        return mg_fail(err, MG_ERR_INPUT, file, line, col, "setup needs origin=, u= and v= (n= optional)");
    mg_vec3 n = mg_v3_cross(s->u, s->v);
    if (fabs(mg_v3_len(s->u) - 1) > 1e-6 || fabs(mg_v3_len(s->v) - 1) > 1e-6 || fabs(mg_v3_dot(s->u, s->v)) > 1e-6)
        return mg_fail(err, MG_ERR_INPUT, file, line, col, "setup axes u and v must be orthogonal unit vectors");
    if (seen & 0x20) {
        if (mg_v3_len(mg_v3_sub(n, s->n)) > 1e-6)
            return mg_fail(err, MG_ERR_INPUT, file, line, col,
                           "setup n must be u x v = %.6g,%.6g,%.6g (a right-handed machine frame)", n.x, n.y, n.z);
    }
    s->n = n;
    return MG_OK;
}

mg_status mg_gc_setup_parse(const char *text, const char *file, int line, int col, mg_gc_setup *out, mg_error *err)
{
    mg_gc_setup s = mg_gc_setup_identity();
    unsigned seen = 0;
    const char *p = text;
    while (*p) {
        while (*p == ' ' || *p == '\t')
            p++;
        if (!*p)
            break;
        const char *q = p;
        while (*q && *q != ' ' && *q != '\t')
            q++;
        char tok[320];
        if ((size_t)(q - p) >= sizeof tok)
            return mg_fail(err, MG_ERR_INPUT, file, line, col, "setup comment: token too long");
        memcpy(tok, p, (size_t)(q - p));
        tok[q - p] = '\0';
        char *eq = strchr(tok, '=');
        if (!eq || eq == tok)
            return mg_fail(err, MG_ERR_INPUT, file, line, col, "setup comment: expected KEY=VALUE, got '%s'", tok);
        *eq = '\0';
        mg_status st = setup_key(tok, eq + 1, &s, &seen, file, line, col, err);
        if (st != MG_OK)
            return st;
        p = q;
    }
    mg_status st = setup_check(&s, seen, file, line, col, err);
    if (st == MG_OK)
        *out = s;
    return st;
}
