#include "migumi/common.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void copy_str(char *dst, size_t cap, const char *src)
{
    if (!src) {
        dst[0] = '\0';
        return;
    }
    snprintf(dst, cap, "%s", src);
}

mg_status mg_fail(mg_error *err, mg_status code, const char *file, int line, int col,
                  const char *fmt, ...)
{
    if (!err)
        return code;
    err->code = code;
    copy_str(err->file, sizeof err->file, file);
    err->line = line;
    err->col = col;
    err->node[0] = '\0';
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err->msg, sizeof err->msg, fmt, ap);
    va_end(ap);
    return code;
}

mg_status mg_fail_node(mg_error *err, mg_status code, const char *file, const char *node,
                       const char *fmt, ...)
{
    if (!err)
        return code;
    err->code = code;
    copy_str(err->file, sizeof err->file, file);
    err->line = 0;
    err->col = 0;
    copy_str(err->node, sizeof err->node, node);
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err->msg, sizeof err->msg, fmt, ap);
    va_end(ap);
    return code;
}

void mg_error_clear(mg_error *err)
{
    if (err)
        memset(err, 0, sizeof *err);
}

void mg_error_format(const mg_error *err, char *buf, size_t cap)
{
    if (!err || err->code == MG_OK) {
        snprintf(buf, cap, "no error");
        return;
    }
    /* Keep the message on one line whatever the input contained. */
    char msg[sizeof err->msg];
    snprintf(msg, sizeof msg, "%s", err->msg);
    for (char *p = msg; *p; p++)
        if (*p == '\n' || *p == '\r')
            *p = ' ';
    if (err->file[0] && err->node[0])
        snprintf(buf, cap, "%s: node %s: error: %s", err->file, err->node, msg);
    else if (err->file[0] && err->line > 0)
        snprintf(buf, cap, "%s:%d:%d: error: %s", err->file, err->line, err->col, msg);
    else if (err->file[0])
        snprintf(buf, cap, "%s: error: %s", err->file, msg);
    else
        snprintf(buf, cap, "error: %s", msg);
}

void mg_warn(mg_warnings *w, const char *fmt, ...)
{
    if (!w)
        return;
    if (w->count == w->cap) {
        size_t ncap = w->cap ? w->cap * 2 : 8;
        char **n = realloc(w->items, ncap * sizeof *n);
        if (!n)
            return;
        w->items = n;
        w->cap = ncap;
    }
    char tmp[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(tmp, sizeof tmp, fmt, ap);
    va_end(ap);
    char *s = mg_strdup(tmp);
    if (s)
        w->items[w->count++] = s;
}

void mg_warnings_free(mg_warnings *w)
{
    if (!w)
        return;
    for (size_t i = 0; i < w->count; i++)
        free(w->items[i]);
    free(w->items);
    w->items = NULL;
    w->count = w->cap = 0;
}

char *mg_strdup(const char *s)
{
    if (!s)
        return NULL;
    size_t n = strlen(s) + 1;
    char *d = malloc(n);
    if (d)
        memcpy(d, s, n);
    return d;
}

const char *mg_version(void)
{
    return MIGUMI_VERSION;
}
