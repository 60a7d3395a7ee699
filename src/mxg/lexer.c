/* MXG lexer: see lexer.h and docs/mxg-language.md ("Lexical structure"). */
#include "lexer.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void mx_lex_init(mg_lexer *lx, const char *text, size_t len, const char *file)
{
    lx->src = text ? text : "";
    lx->len = text ? len : 0;
    lx->pos = 0;
    lx->line = 1;
    lx->col = 1;
    lx->file = file;
    /* A UTF-8 byte order mark at the very start is ignored. */
    if (lx->len >= 3 && (unsigned char)lx->src[0] == 0xEF && (unsigned char)lx->src[1] == 0xBB &&
        (unsigned char)lx->src[2] == 0xBF)
        lx->pos = 3;
}

size_t mx_utf8_seq(const unsigned char *s, size_t avail, unsigned *cp)
{
    if (avail == 0)
        return 0;
    unsigned c = s[0];
    size_t n = 0;
    unsigned v, min;
    if (c < 0x80) {
        if (cp)
            *cp = c;
        return 1;
    } else if (c >= 0xC2 && c <= 0xDF) {
        n = 2;
        v = c & 0x1F;
        min = 0x80;
    } else if (c >= 0xE0 && c <= 0xEF) {
        n = 3;
        v = c & 0x0F;
        min = 0x800;
    } else if (c >= 0xF0 && c <= 0xF4) {
        n = 4;
        v = c & 0x07;
        min = 0x10000;
    } else {
        return 0;
    }
    if (avail < n)
        return 0;
    for (size_t i = 1; i < n; i++) {
        if ((s[i] & 0xC0) != 0x80)
            return 0;
        v = (v << 6) | (s[i] & 0x3Fu);
    }
    if (v < min || v > 0x10FFFF || (v >= 0xD800 && v <= 0xDFFF))
        return 0;
    if (cp)
        *cp = v;
    return n;
}

static int peekc(const mg_lexer *lx, size_t off)
{
    return lx->pos + off < lx->len ? (unsigned char)lx->src[lx->pos + off] : -1;
}

/* Advance over n bytes of one already-validated character (or ASCII bytes). */
static void adv(mg_lexer *lx, size_t n)
{
    for (size_t i = 0; i < n && lx->pos < lx->len; i++) {
        unsigned char c = (unsigned char)lx->src[lx->pos++];
        if (c == '\n') {
            if (lx->line < 0x7fffffff)
                lx->line++;
            lx->col = 1;
        } else if ((c & 0xC0) != 0x80) {
            if (lx->col < 0x7fffffff)
                lx->col++;
        }
    }
}

static mg_status lfail(const mg_lexer *lx, mg_error *err, int line, int col, const char *fmt, ...)
    __attribute__((format(printf, 5, 6)));

static mg_status lfail(const mg_lexer *lx, mg_error *err, int line, int col, const char *fmt, ...)
{
    char msg[900];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    return mg_fail(err, MG_ERR_INPUT, lx->file, line, col, "%s", msg);
}

/* Error for a byte that cannot start a token (or a bad byte in a comment/string). */
static mg_status bad_char(const mg_lexer *lx, mg_error *err, const char *where)
{
    const unsigned char *s = (const unsigned char *)lx->src + lx->pos;
    size_t avail = lx->len - lx->pos;
    unsigned cp = 0;
    if (s[0] == 0)
        return lfail(lx, err, lx->line, lx->col, "NUL byte%s (is this a binary file?)", where);
    size_t n = mx_utf8_seq(s, avail, &cp);
    if (n == 0)
        return lfail(lx, err, lx->line, lx->col, "invalid UTF-8 byte 0x%02x%s", s[0], where);
    if (cp < 0x20 || cp == 0x7f)
        return lfail(lx, err, lx->line, lx->col, "control character 0x%02x%s%s", cp, where,
                     where[0] ? "" : " (is this a binary file?)");
    if (cp < 0x80)
        return lfail(lx, err, lx->line, lx->col, "unexpected character '%c'", (char)cp);
    return lfail(lx, err, lx->line, lx->col,
                 "unexpected character U+%04X (non-ASCII text is only allowed in strings and "
                 "comments)",
                 cp);
}

static bool is_ident_start(int c)
{
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '_';
}

static bool is_digit(int c)
{
    return c >= '0' && c <= '9';
}

static mg_status skip_space(mg_lexer *lx, mg_error *err)
{
    for (;;) {
        int c = peekc(lx, 0);
        if (c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v') {
            adv(lx, 1);
        } else if (c == '#') {
            adv(lx, 1);
            for (;;) {
                c = peekc(lx, 0);
                if (c < 0 || c == '\n')
                    break;
                if (c == '\t' || c == '\r') {
                    adv(lx, 1);
                    continue;
                }
                unsigned cp = 0;
                size_t n = mx_utf8_seq((const unsigned char *)lx->src + lx->pos, lx->len - lx->pos,
                                       &cp);
                if (n == 0 || cp < 0x20 || cp == 0x7f)
                    return bad_char(lx, err, " in a comment");
                adv(lx, n);
            }
        } else {
            return MG_OK;
        }
    }
}

static mg_status lex_number(mg_lexer *lx, mg_token *tok, mg_error *err)
{
    size_t b = lx->pos, p = lx->pos;
    size_t ndig = 0;
    while (p < lx->len && is_digit((unsigned char)lx->src[p])) {
        p++;
        ndig++;
    }
    if (p < lx->len && lx->src[p] == '.') {
        p++;
        while (p < lx->len && is_digit((unsigned char)lx->src[p])) {
            p++;
            ndig++;
        }
    }
    if (ndig == 0)
        return lfail(lx, err, lx->line, lx->col, "unexpected character '.'");
    if (p < lx->len && (lx->src[p] == 'e' || lx->src[p] == 'E')) {
        size_t q = p + 1;
        if (q < lx->len && (lx->src[q] == '+' || lx->src[q] == '-'))
            q++;
        if (q < lx->len && is_digit((unsigned char)lx->src[q])) {
            while (q < lx->len && is_digit((unsigned char)lx->src[q]))
                q++;
            p = q;
        } else {
            return lfail(lx, err, lx->line, lx->col, "malformed number: exponent has no digits");
        }
    }
    if (p < lx->len && (is_ident_start((unsigned char)lx->src[p]) || lx->src[p] == '.')) {
        /* 12mm, 1.5.2, 3x: say so instead of a confusing parse error later. */
        size_t q = p;
        while (q < lx->len && q - p < 32 &&
               (is_ident_start((unsigned char)lx->src[q]) || is_digit((unsigned char)lx->src[q]) ||
                lx->src[q] == '.'))
            q++;
        return lfail(lx, err, lx->line, lx->col,
                     "malformed number: '%.*s' right after the digits (lengths take no unit "
                     "suffix; see 'units')",
                     (int)(q - p), lx->src + p);
    }
    size_t n = p - b;
    char small[64];
    char *buf = n < sizeof small ? small : malloc(n + 1);
    if (!buf)
        return mg_fail(err, MG_ERR_NOMEM, lx->file, lx->line, lx->col, "out of memory");
    memcpy(buf, lx->src + b, n);
    buf[n] = '\0';
    double v = strtod(buf, NULL);
    if (buf != small)
        free(buf);
    if (!isfinite(v))
        return lfail(lx, err, lx->line, lx->col, "number out of range (%s%.*s)",
                     n > 24 ? "..." : "", (int)(n > 24 ? 24 : n), lx->src + b + (n > 24 ? n - 24 : 0));
    tok->kind = MG_TK_NUMBER;
    tok->num = v;
    tok->start = lx->src + b;
    tok->len = n;
    adv(lx, n);
    return MG_OK;
}

static bool is_hex(int c)
{
    return is_digit(c) || (c >= 'a' && c <= 'f') || (c >= 'A' && c <= 'F');
}

static unsigned hexval(int c)
{
    if (is_digit(c))
        return (unsigned)(c - '0');
    if (c >= 'a' && c <= 'f')
        return (unsigned)(c - 'a' + 10);
    return (unsigned)(c - 'A' + 10);
}

/* Validate a string token; decoding happens in mx_lex_string_value. */
static mg_status lex_string(mg_lexer *lx, mg_token *tok, mg_error *err)
{
    int sl = lx->line, sc = lx->col;
    size_t b = lx->pos;
    adv(lx, 1);
    for (;;) {
        int c = peekc(lx, 0);
        if (c < 0 || c == '\n' || c == '\r')
            return lfail(lx, err, sl, sc, "unterminated string (a string must end on the line it starts)");
        if (c == '"') {
            adv(lx, 1);
            break;
        }
        if (c == '\\') {
            int e = peekc(lx, 1);
            if (e == '"' || e == '\\' || e == 'n' || e == 't') {
                adv(lx, 2);
                continue;
            }
            if (e == 'u') {
                unsigned v = 0;
                for (size_t i = 0; i < 4; i++) {
                    int h = peekc(lx, 2 + i);
                    if (!is_hex(h))
                        return lfail(lx, err, lx->line, lx->col,
                                     "malformed \\u escape (expected 4 hex digits)");
                    v = v * 16 + hexval(h);
                }
                if (v == 0)
                    return lfail(lx, err, lx->line, lx->col, "\\u0000 is not allowed in a string");
                if (v >= 0xD800 && v <= 0xDFFF)
                    return lfail(lx, err, lx->line, lx->col,
                                 "\\u%04X is a UTF-16 surrogate, not a character", v);
                adv(lx, 6);
                continue;
            }
            if (e < 0)
                return lfail(lx, err, sl, sc, "unterminated string");
            if (e >= 0x20 && e < 0x7f)
                return lfail(lx, err, lx->line, lx->col,
                             "unknown escape '\\%c' (use \\\" \\\\ \\n \\t or \\uXXXX)", (char)e);
            return lfail(lx, err, lx->line, lx->col,
                         "unknown escape (use \\\" \\\\ \\n \\t or \\uXXXX)");
        }
        if (c == '\t') {
            adv(lx, 1);
            continue;
        }
        unsigned cp = 0;
        size_t n = mx_utf8_seq((const unsigned char *)lx->src + lx->pos, lx->len - lx->pos, &cp);
        if (n == 0 || cp < 0x20 || cp == 0x7f)
            return bad_char(lx, err, " in a string");
        adv(lx, n);
    }
    tok->kind = MG_TK_STRING;
    tok->start = lx->src + b;
    tok->len = lx->pos - b;
    return MG_OK;
}

mg_status mx_lex_next(mg_lexer *lx, mg_token *tok, mg_error *err)
{
    memset(tok, 0, sizeof *tok);
    mg_status s = skip_space(lx, err);
    if (s != MG_OK)
        return s;
    tok->line = lx->line;
    tok->col = lx->col;
    tok->start = lx->src + lx->pos;
    int c = peekc(lx, 0);
    if (c < 0) {
        tok->kind = MG_TK_EOF;
        return MG_OK;
    }
    if (is_ident_start(c)) {
        size_t b = lx->pos, p = lx->pos;
        while (p < lx->len && (is_ident_start((unsigned char)lx->src[p]) ||
                               is_digit((unsigned char)lx->src[p])))
            p++;
        tok->kind = MG_TK_IDENT;
        tok->len = p - b;
        adv(lx, p - b);
        return MG_OK;
    }
    if (is_digit(c) || (c == '.' && is_digit(peekc(lx, 1))))
        return lex_number(lx, tok, err);
    if (c == '"')
        return lex_string(lx, tok, err);
    mg_tok_kind k;
    switch (c) {
    case '{': k = MG_TK_LBRACE; break;
    case '}': k = MG_TK_RBRACE; break;
    case '(': k = MG_TK_LPAREN; break;
    case ')': k = MG_TK_RPAREN; break;
    case '[': k = MG_TK_LBRACKET; break;
    case ']': k = MG_TK_RBRACKET; break;
    case ',': k = MG_TK_COMMA; break;
    case '=': k = MG_TK_ASSIGN; break;
    case '+': k = MG_TK_PLUS; break;
    case '-': k = MG_TK_MINUS; break;
    case '*': k = MG_TK_STAR; break;
    case '/': k = MG_TK_SLASH; break;
    case '^': k = MG_TK_CARET; break;
    case ';': k = MG_TK_SEMI; break;
    default:
        return bad_char(lx, err, "");
    }
    tok->kind = k;
    tok->len = 1;
    adv(lx, 1);
    return MG_OK;
}

static size_t put_utf8(char *o, unsigned v)
{
    if (v < 0x80) {
        o[0] = (char)v;
        return 1;
    }
    if (v < 0x800) {
        o[0] = (char)(0xC0 | (v >> 6));
        o[1] = (char)(0x80 | (v & 0x3F));
        return 2;
    }
    o[0] = (char)(0xE0 | (v >> 12));
    o[1] = (char)(0x80 | ((v >> 6) & 0x3F));
    o[2] = (char)(0x80 | (v & 0x3F));
    return 3;
}

mg_status mx_lex_string_value(const mg_lexer *lx, const mg_token *tok, char **out, mg_error *err)
{
    *out = NULL;
    size_t n = tok->len >= 2 ? tok->len - 2 : 0;
    const char *s = tok->start + 1;
    char *o = malloc(n + 1);
    if (!o)
        return mg_fail(err, MG_ERR_NOMEM, lx->file, tok->line, tok->col, "out of memory");
    size_t k = 0;
    for (size_t i = 0; i < n; i++) {
        if (s[i] != '\\') {
            o[k++] = s[i];
            continue;
        }
        char e = s[++i];
        if (e == 'n')
            o[k++] = '\n';
        else if (e == 't')
            o[k++] = '\t';
        else if (e == 'u') {
            unsigned v = 0;
            for (size_t d = 0; d < 4; d++)
                v = v * 16 + hexval((unsigned char)s[i + 1 + d]);
            i += 4;
            k += put_utf8(o + k, v); /* \uXXXX is at most 3 bytes, the escape is 6 */
        } else
            o[k++] = e;
    }
    o[k] = '\0';
    *out = o;
    return MG_OK;
}

const char *mx_tok_kind_text(mg_tok_kind k)
{
    switch (k) {
    case MG_TK_EOF: return "end of file";
    case MG_TK_IDENT: return "a name";
    case MG_TK_NUMBER: return "a number";
    case MG_TK_STRING: return "a string";
    case MG_TK_LBRACE: return "'{'";
    case MG_TK_RBRACE: return "'}'";
    case MG_TK_LPAREN: return "'('";
    case MG_TK_RPAREN: return "')'";
    case MG_TK_LBRACKET: return "'['";
    case MG_TK_RBRACKET: return "']'";
    case MG_TK_COMMA: return "','";
    case MG_TK_ASSIGN: return "'='";
    case MG_TK_PLUS: return "'+'";
    case MG_TK_MINUS: return "'-'";
    case MG_TK_STAR: return "'*'";
    case MG_TK_SLASH: return "'/'";
    case MG_TK_CARET: return "'^'";
    case MG_TK_SEMI: return "';'";
    case MG_TK_ERROR: return "an invalid token";
    }
    return "?";
}

void mx_tok_describe(const mg_token *tok, char *buf, size_t cap)
{
    switch (tok->kind) {
    case MG_TK_IDENT:
        if (tok->len > 40)
            snprintf(buf, cap, "'%.40s...'", tok->start);
        else
            snprintf(buf, cap, "'%.*s'", (int)tok->len, tok->start);
        break;
    case MG_TK_NUMBER:
        if (tok->len > 24)
            snprintf(buf, cap, "number %.24s...", tok->start);
        else
            snprintf(buf, cap, "number %.*s", (int)tok->len, tok->start);
        break;
    default:
        snprintf(buf, cap, "%s", mx_tok_kind_text(tok->kind));
        break;
    }
}
