/* G-code reader: the RS274 subset GRBL and LinuxCNC share (docs/simulate.md, "Dialect").
 * A line is a block of words; words run in RS274's order of execution (settings, then
 * motion, then program stops) whatever their order on the line. */
#include "gc_internal.h"

#include "migumi/vec.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_MOVES 5000000u /* about 0.7 GB of moves at most */
#define MAX_CODES 16

typedef struct word {
    bool have;
    double v;
    int col;
} word;

typedef struct code {
    int v10;   /* code times 10: G91.1 = 911 */
    int col;
} code;

typedef struct block {
    word w[26];          /* by letter (G and M unused here) */
    code g[MAX_CODES], m[MAX_CODES];
    int ng, nm;
} block;

/* Modal state between blocks. */
typedef struct state {
    mg_vec3 pos;
    bool known[3];
    int motion;          /* -1: none (G80 or not set), 0..3 */
    mg_gc_plane plane;
    bool incremental;    /* G91 */
    bool arc_absolute;   /* G90.1 */
    bool inch;           /* G20 */
    double feed;         /* mm/min, 0 = not set */
    double spindle;      /* rpm commanded */
    bool spindle_on;
    int tool;
    bool ended;
} state;

typedef struct reader {
    const char *file;
    const mg_gcode_opts *o;
    mg_warnings *w;
    mg_error *err;
    mg_gcode *g;
    state st;
    int line;
    bool warned_g54, warned_g64, warned_after_end;
} reader;

mg_gcode_opts mg_gcode_opts_default(void)
{
    return (mg_gcode_opts){.lenient = false};
}

static mg_status fail(reader *r, int col, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static mg_status fail(reader *r, int col, const char *fmt, ...)
{
    char msg[900];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    return mg_fail(r->err, MG_ERR_INPUT, r->file, r->line, col, "%s", msg);
}

static void warn(reader *r, int col, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static void warn(reader *r, int col, const char *fmt, ...)
{
    if (!r->w)
        return;
    char msg[900];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    mg_warn(r->w, "%s:%d:%d: warning: %s", r->file, r->line, col, msg);
}

/* An unsupported word or code: an error, or with --lenient a warning (and ignored). */
static mg_status unsupported(reader *r, int col, const char *what)
{
    if (r->o->lenient) {
        warn(r, col, "%s is not supported; ignored (--lenient)", what);
        return MG_OK;
    }
    return fail(r, col, "%s is not supported (the simulator reads GRBL/LinuxCNC G0-G3; see docs/simulate.md)",
                what);
}

/* ---- lexing one line ---- */

static bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r'; }

/* A number: [+-] digits [. digits] or [+-] . digits; no exponent (RS274 has none). */
static mg_status lex_number(reader *r, const char *s, size_t n, size_t *i, double *out)
{
    size_t start = *i, k = *i;
    while (k < n && is_space(s[k]))
        k++;
    size_t nstart = k;
    if (k < n && (s[k] == '+' || s[k] == '-'))
        k++;
    size_t digits = 0;
    while (k < n && s[k] >= '0' && s[k] <= '9')
        k++, digits++;
    if (k < n && s[k] == '.') {
        k++;
        while (k < n && s[k] >= '0' && s[k] <= '9')
            k++, digits++;
    }
    if (digits == 0)
        return fail(r, (int)start + 1, "expected a number after '%c'", start > 0 ? s[start - 1] : '?');
    if (k - nstart > 40)
        return fail(r, (int)nstart + 1, "number too long");
    char buf[48];
    memcpy(buf, s + nstart, k - nstart);
    buf[k - nstart] = '\0';
    double v = strtod(buf, NULL);
    if (!isfinite(v) || fabs(v) > 1.0e9)
        return fail(r, (int)nstart + 1, "number %s is out of range", buf);
    *out = v;
    *i = k;
    return MG_OK;
}

static bool starts_with_word(const char *s, size_t n, const char *w)
{
    size_t m = strlen(w);
    return n >= m && strncmp(s, w, m) == 0;
}

/* A comment's text: read a setup header, ignore everything else. */
static mg_status comment(reader *r, const char *s, size_t n, int col)
{
    while (n && is_space(*s))
        s++, n--, col++;
    if (!starts_with_word(s, n, "migumi-setup"))
        return MG_OK;
    if (r->g->have_setup)
        return fail(r, col, "a second (migumi-setup ...) comment (one per file)");
    char body[1024];
    size_t m = n - strlen("migumi-setup");
    if (m >= sizeof body)
        return fail(r, col, "setup comment too long");
    memcpy(body, s + strlen("migumi-setup"), m);
    body[m] = '\0';
    mg_status st = mg_gc_setup_parse(body, r->file, r->line, col, &r->g->setup, r->err);
    if (st == MG_OK)
        r->g->have_setup = true;
    return st;
}

static mg_status add_code(reader *r, code *list, int *n, double v, int col, char letter)
{
    double t = v * 10.0;
    long v10 = lround(t);
    if (v < 0 || fabs(t - (double)v10) > 1e-6 || v10 > 100000)
        return fail(r, col, "%c%g is not a valid code", letter, v);
    if (*n >= MAX_CODES)
        return fail(r, col, "too many %c codes on one line", letter);
    list[*n].v10 = (int)v10;
    list[*n].col = col;
    (*n)++;
    return MG_OK;
}

/* Split one line into words, comments handled on the way. */
static mg_status lex_line(reader *r, const char *s, size_t n, block *b)
{
    memset(b, 0, sizeof *b);
    size_t i = 0;
    while (i < n) {
        char c = s[i];
        int col = (int)i + 1;
        if (is_space(c)) {
            i++;
            continue;
        }
        if (c == ';') {
            return comment(r, s + i + 1, n - i - 1, col + 1);
        }
        if (c == '(') {
            size_t k = i + 1;
            while (k < n && s[k] != ')') {
                if (s[k] == '(')
                    return fail(r, (int)k + 1, "nested '(' in a comment");
                k++;
            }
            if (k >= n)
                return fail(r, col, "comment not closed with ')'");
            mg_status st = comment(r, s + i + 1, k - i - 1, col + 1);
            if (st != MG_OK)
                return st;
            i = k + 1;
            continue;
        }
        if (c == ')')
            return fail(r, col, "')' without '('");
        if ((unsigned char)c < 0x20 || (unsigned char)c >= 0x7f)
            return fail(r, col, "invalid character 0x%02x outside a comment", (unsigned char)c);
        char L = c;
        if (L >= 'a' && L <= 'z')
            L = (char)(L - 'a' + 'A');
        if (L < 'A' || L > 'Z') {
            if (c == '%')
                return fail(r, col, "'%%' is only allowed alone on the first or last line");
            if (c == '/') {
                mg_status st = unsupported(r, col, "block delete '/'");
                if (st != MG_OK)
                    return st;
                i++;
                continue;
            }
            return fail(r, col, "unexpected '%c' (expected a word such as G1 or X10)", c);
        }
        i++;
        double v = 0;
        mg_status st = lex_number(r, s, n, &i, &v);
        if (st != MG_OK)
            return st;
        if (L == 'G') {
            st = add_code(r, b->g, &b->ng, v, col, 'G');
        } else if (L == 'M') {
            st = add_code(r, b->m, &b->nm, v, col, 'M');
        } else if (strchr("XYZIJKRFSTNP", L)) {
            word *w = &b->w[L - 'A'];
            if (w->have)
                return fail(r, col, "word %c given twice on one line", L);
            *w = (word){true, v, col};
        } else {
            char what[48];
            snprintf(what, sizeof what, "word '%c'%s", L,
                     strchr("ABCUVW", L) ? " (only X, Y and Z axes)" : "");
            st = unsupported(r, col, what);
        }
        if (st != MG_OK)
            return st;
    }
    return MG_OK;
}

/* ---- executing a block ---- */

static mg_status push_move(reader *r, const mg_gc_move *m)
{
    mg_gcode *g = r->g;
    if (g->nmoves >= MAX_MOVES)
        return fail(r, 1, "more than %u moves", MAX_MOVES);
    if (g->nmoves == g->cap) {
        size_t cap = g->cap ? 2 * g->cap : 256;
        mg_gc_move *nm = realloc(g->moves, cap * sizeof *nm);
        if (!nm)
            return mg_fail(r->err, MG_ERR_NOMEM, r->file, r->line, 1, "out of memory");
        g->moves = nm;
        g->cap = cap;
    }
    g->moves[g->nmoves++] = *m;
    return MG_OK;
}

static double unit(const reader *r) { return r->st.inch ? 25.4 : 1.0; }

static mg_status check_coord(reader *r, double v, int col, char L)
{
    if (fabs(v) > MG_GC_MAX_COORD)
        return fail(r, col, "%c is %g mm, beyond +-%g mm", L, v, MG_GC_MAX_COORD);
    return MG_OK;
}

/* Group of a G code (v10), or -1 for an unsupported one. */
enum { GR_MOTION, GR_PLANE, GR_DIST, GR_ARCDIST, GR_UNITS, GR_FEEDMODE, GR_COMP, GR_TLO, GR_COORD,
       GR_PATH, GR_DWELL, GR_N };

static int g_group(int v10)
{
    switch (v10) {
    case 0: case 10: case 20: case 30: case 800: return GR_MOTION;
    case 170: case 180: case 190: return GR_PLANE;
    case 900: case 910: return GR_DIST;
    case 901: case 911: return GR_ARCDIST;
    case 200: case 210: return GR_UNITS;
    case 940: return GR_FEEDMODE;
    case 400: return GR_COMP;
    case 490: return GR_TLO;
    case 540: return GR_COORD;
    case 610: case 640: return GR_PATH;
    case 40: return GR_DWELL;
    default: return -1;
    }
}

static const char *g_hint(int v10)
{
    switch (v10) {
    case 410: case 420: return " (cutter compensation: offset the path in CAM)";
    case 430: return " (tool length offsets)";
    case 930: return " (inverse-time feed)";
    case 920: case 921: return " (coordinate offsets)";
    case 530: return " (machine coordinates)";
    case 280: case 300: return " (return to home)";
    default:
        if (v10 >= 550 && v10 <= 593)
            return " (only G54, whose offset the setup comment defines)";
        if (v10 >= 810 && v10 <= 890)
            return " (canned cycles)";
        return "";
    }
}

static int m_kind(int v10)
{
    switch (v10) {
    case 0: case 10: case 20: case 300: case 30: case 40: case 50: case 60: case 70: case 80: case 90:
        return 1;
    default:
        return 0;
    }
}

/* Find which codes of each group the block holds; two of one group is an error. */
static mg_status sort_codes(reader *r, const block *b, int grp[GR_N], int grpcol[GR_N])
{
    for (int k = 0; k < GR_N; k++)
        grp[k] = -1;
    for (int i = 0; i < b->ng; i++) {
        int v = b->g[i].v10, gr = g_group(v);
        char name[32];
        if (v % 10)
            snprintf(name, sizeof name, "G%d.%d", v / 10, v % 10);
        else
            snprintf(name, sizeof name, "G%d", v / 10);
        if (gr < 0) {
            char what[96];
            snprintf(what, sizeof what, "%s%s", name, g_hint(v));
            mg_status st = unsupported(r, b->g[i].col, what);
            if (st != MG_OK)
                return st;
            continue;
        }
        if (grp[gr] >= 0)
            return fail(r, b->g[i].col, "%s conflicts with another G code of its group on this line", name);
        grp[gr] = v;
        grpcol[gr] = b->g[i].col;
    }
    return MG_OK;
}

static mg_status run_m(reader *r, const block *b, bool *stop)
{
    int spindle = -1, seen_stop = 0;
    for (int i = 0; i < b->nm; i++) {
        int v = b->m[i].v10;
        if (v % 10 || !m_kind(v)) {
            char what[48];
            snprintf(what, sizeof what, "M%g", v / 10.0);
            mg_status st = unsupported(r, b->m[i].col, what);
            if (st != MG_OK)
                return st;
            continue;
        }
        v /= 10;
        if (v >= 3 && v <= 5) {
            if (spindle >= 0)
                return fail(r, b->m[i].col, "two spindle codes (M3/M4/M5) on one line");
            spindle = v;
        } else if (v == 2 || v == 30 || v == 0 || v == 1) {
            if (seen_stop++)
                return fail(r, b->m[i].col, "two program stop codes on one line");
            if (v == 2 || v == 30)
                *stop = true;
        }
    }
    if (spindle == 3 || spindle == 4)
        r->st.spindle_on = true;
    else if (spindle == 5)
        r->st.spindle_on = false;
    return MG_OK;
}

/* Plane axes: (first, second, normal). */
static void plane_axes(mg_gc_plane p, int ax[3])
{
    static const int t[3][3] = {{0, 1, 2}, {2, 0, 1}, {1, 2, 0}};
    for (int k = 0; k < 3; k++)
        ax[k] = t[p][k];
}

static mg_status arc_centre(reader *r, const block *b, bool cw, mg_vec3 s, mg_vec3 e, mg_vec3 *c,
                            int mcol)
{
    int ax[3];
    plane_axes(r->st.plane, ax);
    const word *off[3] = {&b->w['I' - 'A'], &b->w['J' - 'A'], &b->w['K' - 'A']};
    const word *R = &b->w['R' - 'A'];
    static const char *const pname[3] = {"G17 (XY)", "G18 (ZX)", "G19 (YZ)"};
    if (off[ax[2]]->have)
        return fail(r, off[ax[2]]->col, "%c is not a centre offset in the %s plane", "IJK"[ax[2]],
                    pname[r->st.plane]);
    bool ijk = off[ax[0]]->have || off[ax[1]]->have;
    if (ijk && R->have)
        return fail(r, R->col, "an arc takes either R or I/J/K, not both");
    if (!ijk && !R->have)
        return fail(r, mcol, "arc without a centre: give I/J/K (%c%c) or R", "IJK"[ax[0]], "IJK"[ax[1]]);
    *c = s;
    double s0 = mg_v3_get(s, ax[0]), s1 = mg_v3_get(s, ax[1]);
    double e0 = mg_v3_get(e, ax[0]), e1 = mg_v3_get(e, ax[1]);
    if (ijk) {
        for (int k = 0; k < 2; k++) {
            const word *w = off[ax[k]];
            if (r->st.arc_absolute && !w->have)
                return fail(r, mcol, "G90.1 arcs need both centre words (%c and %c)", "IJK"[ax[0]],
                            "IJK"[ax[1]]);
            double v = w->have ? w->v * unit(r) : 0.0;
            if (w->have && check_coord(r, v, w->col, "IJK"[ax[k]]) != MG_OK)
                return MG_ERR_INPUT;
            mg_v3_set(c, ax[k], r->st.arc_absolute ? v : mg_v3_get(s, ax[k]) + v);
        }
        return MG_OK;
    }
    double rad = R->v * unit(r);
    if (check_coord(r, rad, R->col, 'R') != MG_OK)
        return MG_ERR_INPUT;
    double dx = e0 - s0, dy = e1 - s1, d = hypot(dx, dy);
    if (d < 1e-9)
        return fail(r, R->col, "an R arc needs an end point apart from its start (full circles need I/J/K)");
    if (fabs(rad) < 1e-9)
        return fail(r, R->col, "arc radius R is zero");
    double h2 = rad * rad - d * d / 4.0;
    if (h2 < 0) {
        if (d / 2.0 - fabs(rad) > MG_GC_ARC_TOL)
            return fail(r, R->col, "R %.4f mm is shorter than half the chord (%.4f mm)", fabs(rad), d / 2.0);
        h2 = 0;
    }
    /* Centre left of the chord for a counter-clockwise arc of at most 180 degrees. */
    double h = sqrt(h2) / d;
    if (cw)
        h = -h;
    if (rad < 0)
        h = -h;
    mg_v3_set(c, ax[0], s0 + dx / 2.0 - h * dy);
    mg_v3_set(c, ax[1], s1 + dy / 2.0 + h * dx);
    return MG_OK;
}

static mg_status emit_arc(reader *r, const block *b, bool cw, mg_vec3 s, mg_vec3 e, int mcol)
{
    mg_vec3 c;
    mg_status st = arc_centre(r, b, cw, s, e, &c, mcol);
    if (st != MG_OK)
        return st;
    int ax[3];
    plane_axes(r->st.plane, ax);
    double s0 = mg_v3_get(s, ax[0]) - mg_v3_get(c, ax[0]), s1 = mg_v3_get(s, ax[1]) - mg_v3_get(c, ax[1]);
    double e0 = mg_v3_get(e, ax[0]) - mg_v3_get(c, ax[0]), e1 = mg_v3_get(e, ax[1]) - mg_v3_get(c, ax[1]);
    double r0 = hypot(s0, s1), r1 = hypot(e0, e1), dr = fabs(r1 - r0);
    if (r0 < 1e-6)
        return fail(r, mcol, "arc centre coincides with its start (radius 0)");
    if (dr > MG_GC_ARC_TOL && (dr > MG_GC_ARC_TOL_BIG || dr > MG_GC_ARC_TOL_REL * r0))
        return fail(r, mcol, "arc end is %.4f mm off its radius (start radius %.4f, end %.4f; tolerance %g mm "
                    "and %g mm or %g%% of r)", dr, r0, r1, MG_GC_ARC_TOL, MG_GC_ARC_TOL_BIG, MG_GC_ARC_TOL_REL * 100);
    double a0 = atan2(s1, s0), a1 = atan2(e1, e0), sw = a1 - a0;
    const double eps = 5e-7; /* rad: an end this close to the start is a full circle */
    if (cw && sw >= -eps)
        sw -= 2 * MG_PI;
    else if (!cw && sw <= eps)
        sw += 2 * MG_PI;
    mg_gc_move m = {.arc = true, .a = s, .b = e, .plane = r->st.plane, .c = c, .radius = r0, .a0 = a0,
                    .sweep = sw, .feed = r->st.feed, .spindle = r->st.spindle_on ? r->st.spindle : 0,
                    .tool = r->st.tool, .line = r->line};
    /* The arc runs on its start radius; a controller closes the small gap to the
     * programmed end with the last segment, so does this. */
    mg_vec3 end = mg_gc_move_point(&m, 1.0);
    m.b = end;
    st = push_move(r, &m);
    if (st == MG_OK && mg_v3_len(mg_v3_sub(end, e)) > 1e-9) {
        mg_gc_move l = m;
        l.arc = false;
        l.a = end;
        l.b = e;
        st = push_move(r, &l);
    }
    return st;
}

static mg_status motion(reader *r, const block *b, int mcol)
{
    state *S = &r->st;
    static const char ax_l[3] = {'X', 'Y', 'Z'};
    bool any = false;
    mg_vec3 t = S->pos;
    bool known[3];
    for (int k = 0; k < 3; k++) {
        const word *w = &b->w[ax_l[k] - 'A'];
        known[k] = S->known[k];
        if (!w->have)
            continue;
        any = true;
        double v = w->v * unit(r);
        if (S->incremental) {
            if (!S->known[k])
                return fail(r, w->col, "G91 move of %c from an unknown position (set it with G90 first)", ax_l[k]);
            v += mg_v3_get(S->pos, k);
        }
        mg_status st = check_coord(r, v, w->col, ax_l[k]);
        if (st != MG_OK)
            return st;
        mg_v3_set(&t, k, v);
        known[k] = true;
    }
    bool arcw = b->w['I' - 'A'].have || b->w['J' - 'A'].have || b->w['K' - 'A'].have || b->w['R' - 'A'].have;
    int mo = S->motion;
    if (arcw && mo != 2 && mo != 3) {
        int col = b->w['I' - 'A'].have ? b->w['I' - 'A'].col : b->w['J' - 'A'].have ? b->w['J' - 'A'].col
                : b->w['K' - 'A'].have ? b->w['K' - 'A'].col : b->w['R' - 'A'].col;
        return fail(r, col, "I/J/K/R given without an arc (G2/G3)");
    }
    bool full_circle = (mo == 2 || mo == 3) && arcw && !b->w['R' - 'A'].have;
    if (!any && !full_circle)
        return MG_OK;
    if (mo < 0)
        return fail(r, mcol, "coordinates with no motion mode in force (give G0, G1, G2 or G3)");
    bool start_known = S->known[0] && S->known[1] && S->known[2];
    if (!start_known) {
        if (mo != 0)
            return fail(r, mcol, "feed move from an unknown position: the program must first set X, Y and Z with G0");
        S->pos = t;
        memcpy(S->known, known, sizeof known);
        return MG_OK;
    }
    if (mo != 0 && !(S->feed > 0))
        return fail(r, mcol, "feed move with no feed rate set (F)");
    mg_status st;
    if (mo <= 1) {
        mg_gc_move m = {.arc = false, .rapid = mo == 0, .a = S->pos, .b = t, .feed = mo == 0 ? 0 : S->feed,
                        .spindle = S->spindle_on ? S->spindle : 0, .tool = S->tool, .line = r->line};
        st = mg_v3_len(mg_v3_sub(t, S->pos)) > 0 ? push_move(r, &m) : MG_OK;
    } else {
        st = emit_arc(r, b, mo == 2, S->pos, t, mcol);
    }
    S->pos = t;
    return st;
}

static mg_status run_block(reader *r, const block *b)
{
    state *S = &r->st;
    int grp[GR_N], gcol[GR_N];
    mg_status st = sort_codes(r, b, grp, gcol);
    if (st != MG_OK)
        return st;
    const word *P = &b->w['P' - 'A'];
    if (P->have && grp[GR_DWELL] < 0)
        return fail(r, P->col, "P is only read with G4 (arc turns with P are not supported)");
    if (grp[GR_DWELL] >= 0) {
        if (!P->have || P->v < 0)
            return fail(r, gcol[GR_DWELL], "G4 needs P with the dwell time in seconds (>= 0)");
        r->g->dwell_s += P->v;
    }
    const word *F = &b->w['F' - 'A'];
    if (F->have) {
        if (!(F->v > 0))
            return fail(r, F->col, "feed rate F must be positive");
    }
    const word *Sw = &b->w['S' - 'A'];
    if (Sw->have) {
        if (Sw->v < 0)
            return fail(r, Sw->col, "spindle speed S must not be negative");
        S->spindle = Sw->v;
    }
    const word *T = &b->w['T' - 'A'];
    if (T->have) {
        if (T->v < 0 || T->v != floor(T->v) || T->v > 1e6)
            return fail(r, T->col, "tool number T must be a whole number >= 0");
        S->tool = (int)T->v;
    }
    const word *N = &b->w['N' - 'A'];
    if (N->have && (N->v < 0 || N->v != floor(N->v)))
        return fail(r, N->col, "line number N must be a whole number >= 0");
    bool stop = false;
    st = run_m(r, b, &stop);
    if (st != MG_OK)
        return st;
    if (grp[GR_PLANE] >= 0)
        S->plane = grp[GR_PLANE] == 170 ? MG_GC_XY : grp[GR_PLANE] == 180 ? MG_GC_ZX : MG_GC_YZ;
    if (grp[GR_UNITS] >= 0) {
        S->inch = grp[GR_UNITS] == 200;
        if (S->inch)
            r->g->inch = true;
    }
    if (F->have)
        S->feed = F->v * unit(r); /* F is read in the units of its own line */
    if (grp[GR_COORD] >= 0 && !r->warned_g54) {
        warn(r, gcol[GR_COORD], "G54 is taken as the setup's origin (no offset applied)");
        r->warned_g54 = true;
    }
    if (grp[GR_PATH] == 640 && !r->warned_g64) {
        warn(r, gcol[GR_PATH], "G64 path blending is ignored: the programmed path is simulated");
        r->warned_g64 = true;
    }
    if (grp[GR_DIST] >= 0)
        S->incremental = grp[GR_DIST] == 910;
    if (grp[GR_ARCDIST] >= 0)
        S->arc_absolute = grp[GR_ARCDIST] == 901;
    int mcol = 1;
    if (grp[GR_MOTION] >= 0) {
        int v = grp[GR_MOTION];
        S->motion = v == 800 ? -1 : v / 10;
        mcol = gcol[GR_MOTION];
    } else {
        for (int k = 0; k < 26; k++)
            if (b->w[k].have) {
                mcol = b->w[k].col;
                break;
            }
    }
    if (grp[GR_MOTION] == 800) {
        for (int k = 0; k < 3; k++)
            if (b->w["XYZ"[k] - 'A'].have)
                return fail(r, b->w["XYZ"[k] - 'A'].col, "coordinates on a G80 (motion cancelled) line");
    }
    st = motion(r, b, mcol);
    if (st != MG_OK)
        return st;
    if (stop)
        S->ended = true;
    return MG_OK;
}

/* The whole line is '%' (with blanks): a tape marker, allowed and ignored. */
static bool is_percent_line(const char *s, size_t n)
{
    size_t k = 0;
    bool pc = false;
    for (; k < n; k++) {
        if (s[k] == '%' && !pc)
            pc = true;
        else if (!is_space(s[k]))
            return false;
    }
    return pc;
}

static bool is_blank_or_comment(const char *s, size_t n)
{
    bool in = false;
    for (size_t k = 0; k < n; k++) {
        char c = s[k];
        if (in) {
            if (c == ')')
                in = false;
        } else if (c == '(') {
            in = true;
        } else if (c == ';') {
            return true;
        } else if (!is_space(c)) {
            return false;
        }
    }
    return true;
}

static mg_status read_line(reader *r, const char *s, size_t n)
{
    if (n > MG_GC_MAX_LINE)
        return fail(r, MG_GC_MAX_LINE + 1, "line longer than %d characters", MG_GC_MAX_LINE);
    for (size_t k = 0; k < n; k++)
        if (s[k] == '\0')
            return fail(r, (int)k + 1, "NUL byte (is this a binary file?)");
    if (is_percent_line(s, n))
        return MG_OK;
    if (r->st.ended) {
        if (!is_blank_or_comment(s, n) && !r->warned_after_end) {
            warn(r, 1, "text after the program end (M2/M30) is ignored");
            r->warned_after_end = true;
        }
        return MG_OK;
    }
    block b;
    mg_status st = lex_line(r, s, n, &b);
    if (st != MG_OK)
        return st;
    return run_block(r, &b);
}

mg_status mg_gcode_parse(const char *text, size_t len, const char *filename, const mg_gcode_opts *o,
                         mg_gcode **out, mg_warnings *w, mg_error *err)
{
    *out = NULL;
    mg_gcode_opts def = mg_gcode_opts_default();
    mg_gcode *g = calloc(1, sizeof *g);
    if (!g)
        return mg_fail(err, MG_ERR_NOMEM, filename, 0, 0, "out of memory");
    g->filename = mg_strdup(filename ? filename : "<gcode>");
    g->setup = mg_gc_setup_identity();
    reader r = {.file = filename ? filename : "<gcode>", .o = o ? o : &def, .w = w, .err = err, .g = g};
    r.st.motion = -1;
    r.st.plane = MG_GC_XY;
    mg_status st = g->filename ? MG_OK : mg_fail(err, MG_ERR_NOMEM, r.file, 0, 0, "out of memory");
    size_t i = 0;
    while (st == MG_OK && i < len) {
        size_t k = i;
        while (k < len && text[k] != '\n')
            k++;
        r.line++;
        st = read_line(&r, text + i, k - i);
        i = k + 1;
    }
    g->nlines = r.line;
    if (st != MG_OK) {
        mg_gcode_free(g);
        return st;
    }
    *out = g;
    return MG_OK;
}

mg_status mg_gcode_load(const char *path, const mg_gcode_opts *o, mg_gcode **out, mg_warnings *w,
                        mg_error *err)
{
    char *text = NULL;
    size_t len = 0;
    *out = NULL;
    mg_status st = mg_read_file(path, &text, &len, err);
    if (st != MG_OK)
        return st;
    st = mg_gcode_parse(text, len, path, o, out, w, err);
    free(text);
    return st;
}

void mg_gcode_free(mg_gcode *g)
{
    if (!g)
        return;
    free(g->filename);
    free(g->moves);
    free(g);
}
