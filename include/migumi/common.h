/* migumi — shared basics: error reporting, small vector types, status codes.
 * Every library function that can fail returns an mg_status and fills an mg_error
 * (when the pointer is non-NULL). The library never prints and never exits. */
#ifndef MIGUMI_COMMON_H
#define MIGUMI_COMMON_H

#include <stddef.h>
#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The SplitMix64 finaliser: a bijective mix of a 64-bit word, for hash keys and digests. */
static inline uint64_t mg_mix64(uint64_t x)
{
    x ^= x >> 30;
    x *= 0xbf58476d1ce4e5b9ULL;
    x ^= x >> 27;
    x *= 0x94d049bb133111ebULL;
    x ^= x >> 31;
    return x;
}

typedef enum mg_status {
    MG_OK = 0,
    MG_ERR_INPUT = 1,       /* malformed or invalid user input (CLI exit code 3) */
    MG_ERR_IO = 2,          /* file could not be read or written (CLI exit code 1) */
    MG_ERR_NOMEM = 3,       /* allocation failed */
    MG_ERR_UNSUPPORTED = 4, /* valid input that this version cannot handle */
    MG_ERR_INTERNAL = 5     /* a bug: an invariant did not hold */
} mg_status;

/* Where and why something failed. file/line/col locate text input (1-based; 0 = unknown);
 * node names a MiGumi-JSON node id when the input was JSON. */
typedef struct mg_error {
    mg_status code;
    char file[512];
    int line;
    int col;
    char node[128];
    char msg[1024];
} mg_error;

/* Fill err (if non-NULL); returns code so callers can `return mg_fail(...)`. */
mg_status mg_fail(mg_error *err, mg_status code, const char *file, int line, int col,
                  const char *fmt, ...) __attribute__((format(printf, 6, 7)));
/* Same, naming a JSON node id instead of a line/column. */
mg_status mg_fail_node(mg_error *err, mg_status code, const char *file, const char *node,
                       const char *fmt, ...) __attribute__((format(printf, 5, 6)));
void mg_error_clear(mg_error *err);
/* "FILE:LINE:COL: error: MSG", "FILE: node ID: error: MSG" or "error: MSG", one line. */
void mg_error_format(const mg_error *err, char *buf, size_t cap);

/* Warnings a reader collects without failing (e.g. an importer's fix-ups). */
typedef struct mg_warnings {
    char **items;
    size_t count;
    size_t cap;
} mg_warnings;
void mg_warn(mg_warnings *w, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
void mg_warnings_free(mg_warnings *w);

typedef struct mg_vec2 { double x, y; } mg_vec2;
typedef struct mg_vec3 { double x, y, z; } mg_vec3;

/* Write `len` bytes to `path` atomically: a temporary file beside it, then rename. */
mg_status mg_write_file_atomic(const char *path, const void *data, size_t len, mg_error *err);
/* Read a whole file; *out is NUL-terminated and must be freed. */
mg_status mg_read_file(const char *path, char **out, size_t *len, mg_error *err);

/* A growable byte buffer for building text output. */
typedef struct mg_buf {
    char *data;
    size_t len;
    size_t cap;
    bool failed; /* an allocation failed; contents are incomplete */
} mg_buf;
void mg_buf_printf(mg_buf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
void mg_buf_append(mg_buf *b, const void *data, size_t len);
void mg_buf_free(mg_buf *b);

char *mg_strdup(const char *s);
const char *mg_version(void);

#define MG_PI 3.14159265358979323846

/* The largest magnitude of any coordinate or length in a model, in mm (1 km). Readers
 * refuse larger values so that every model they accept can be written back as text and
 * read again (docs/reliability.md). */
#define MG_MAX_LENGTH 1e6
/* The largest bit radius any command or file accepts, in mm. */
#define MG_MAX_RADIUS 100.0

#ifdef __cplusplus
}
#endif
#endif
