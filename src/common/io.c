/* O_TMPFILE and linkat need the GNU feature set. */
#define _GNU_SOURCE
#include "migumi/common.h"

#include <errno.h>
#include <fcntl.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/random.h>
#include <time.h>
#include <unistd.h>

/* Atomic writes. The data goes to a new file in the target's directory that nobody else
 * can have opened or planted: an unnamed O_TMPFILE inode where the file system has them
 * (so a kill -9 mid-write leaves nothing behind), otherwise a name with a random suffix
 * opened O_CREAT|O_EXCL|O_NOFOLLOW (an existing file or a planted symlink at that name makes
 * the open fail, never write through it). The file is fsync'ed, renamed over the target
 * and the directory fsync'ed; on every error path the temporary is removed. */

static void random_hex(char *out, size_t n)
{
    unsigned char r[16] = {0};
    size_t want = n / 2 < sizeof r ? n / 2 : sizeof r;
    if (getrandom(r, want, 0) != (ssize_t)want) {
        /* no entropy source: time and address still make a collision unlikely; O_EXCL makes
         * one harmless */
        struct timespec ts;
        clock_gettime(CLOCK_REALTIME, &ts);
        unsigned long long x = (unsigned long long)ts.tv_nsec ^ ((unsigned long long)ts.tv_sec << 20) ^
                               (unsigned long long)(uintptr_t)out ^ (unsigned long long)getpid();
        for (size_t i = 0; i < want; i++, x = x * 6364136223846793005ull + 1442695040888963407ull)
            r[i] = (unsigned char)(x >> 56);
    }
    static const char hex[] = "0123456789abcdef";
    for (size_t i = 0; i < want; i++) {
        out[2 * i] = hex[r[i] >> 4];
        out[2 * i + 1] = hex[r[i] & 15];
    }
    out[2 * want] = '\0';
}

/* The directory part of path ("." when it has none), in buf. */
static void dir_of(const char *path, char *buf, size_t cap)
{
    const char *slash = strrchr(path, '/');
    if (!slash) {
        snprintf(buf, cap, ".");
        return;
    }
    size_t n = slash == path ? 1 : (size_t)(slash - path);
    if (n >= cap)
        n = cap - 1;
    memcpy(buf, path, n);
    buf[n] = '\0';
}

static int write_all(int fd, const void *data, size_t len)
{
    const char *p = data;
    while (len > 0) {
        ssize_t w = write(fd, p, len);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0)
            return w < 0 ? -1 : (errno = EIO, -1);
        p += w;
        len -= (size_t)w;
    }
    return 0;
}

/* Give the unnamed file fd a random name tmp beside the target (tmp is filled in). */
static int link_tmpfile(int fd, char *tmp, size_t cap, const char *path)
{
    char proc[64];
    snprintf(proc, sizeof proc, "/proc/self/fd/%d", fd);
    for (int tries = 0; tries < 16; tries++) {
        char rnd[17];
        random_hex(rnd, 16);
        snprintf(tmp, cap, "%s.tmp-%s", path, rnd);
        if (linkat(AT_FDCWD, proc, AT_FDCWD, tmp, AT_SYMLINK_FOLLOW) == 0)
            return 0;
        if (errno != EEXIST)
            return -1;
    }
    return -1;
}

/* Create the temporary for path: fd and, once it has one, its name in tmp ("" while
 * unnamed). */
static int open_tmp(const char *path, const char *dir, char *tmp, size_t cap)
{
    tmp[0] = '\0';
#ifdef O_TMPFILE
    int fd = open(dir, O_TMPFILE | O_WRONLY | O_CLOEXEC, 0666);
    if (fd >= 0)
        return fd;
    if (errno != EOPNOTSUPP && errno != EISDIR && errno != EINVAL && errno != ENOENT)
        return -1;
#else
    (void)dir;
#endif
    for (int tries = 0; tries < 16; tries++) {
        char rnd[17];
        random_hex(rnd, 16);
        snprintf(tmp, cap, "%s.tmp-%s", path, rnd);
        int f = open(tmp, O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
        if (f >= 0)
            return f;
        if (errno != EEXIST)
            break;
    }
    tmp[0] = '\0';
    return -1;
}

static void fsync_dir(const char *dir)
{
    int d = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (d >= 0) {
        fsync(d); /* best effort: some file systems refuse fsync on a directory */
        close(d);
    }
}

/* Write, flush and name the temporary fd; returns what failed, or NULL. */
static const char *fill_tmp(int fd, char *tmp, size_t cap, const char *path, const void *data,
                            size_t len)
{
    if (write_all(fd, data, len) != 0)
        return "cannot write";
    if (fsync(fd) != 0)
        return "cannot flush to disk";
    if (!tmp[0] && link_tmpfile(fd, tmp, cap, path) != 0) {
        tmp[0] = '\0';
        return "cannot name the temporary file";
    }
    return NULL;
}

mg_status mg_write_file_atomic(const char *path, const void *data, size_t len, mg_error *err)
{
    size_t cap = strlen(path) + 64;
    char *tmp = malloc(cap), *dir = malloc(cap);
    if (!tmp || !dir) {
        free(tmp);
        free(dir);
        return mg_fail(err, MG_ERR_NOMEM, path, 0, 0, "out of memory");
    }
    dir_of(path, dir, cap);
    const char *what = NULL;
    int fd = open_tmp(path, dir, tmp, cap);
    if (fd < 0)
        what = "cannot create a temporary file";
    else
        what = fill_tmp(fd, tmp, cap, path, data, len);
    int e = errno;
    if (fd >= 0 && close(fd) != 0 && !what) {
        e = errno;
        what = "cannot write";
    }
    if (!what && rename(tmp, path) != 0) {
        e = errno;
        what = "cannot rename into place";
    }
    if (what && tmp[0])
        unlink(tmp);
    if (!what)
        fsync_dir(dir);
    free(tmp);
    free(dir);
    if (what)
        return mg_fail(err, MG_ERR_IO, path, 0, 0, "%s: %s", what, strerror(e));
    return MG_OK;
}

mg_status mg_read_file(const char *path, char **out, size_t *len, mg_error *err)
{
    *out = NULL;
    if (len)
        *len = 0;
    FILE *f = fopen(path, "rb");
    if (!f)
        return mg_fail(err, MG_ERR_IO, path, 0, 0, "cannot open: %s", strerror(errno));
    size_t cap = 65536, n = 0;
    char *buf = malloc(cap);
    if (!buf) {
        fclose(f);
        return mg_fail(err, MG_ERR_NOMEM, path, 0, 0, "out of memory");
    }
    for (;;) {
        if (n + 1 >= cap) {
            if (cap > ((size_t)1 << 30)) {
                free(buf);
                fclose(f);
                return mg_fail(err, MG_ERR_INPUT, path, 0, 0, "file larger than 1 GiB");
            }
            char *nb = realloc(buf, cap * 2);
            if (!nb) {
                free(buf);
                fclose(f);
                return mg_fail(err, MG_ERR_NOMEM, path, 0, 0, "out of memory");
            }
            buf = nb;
            cap *= 2;
        }
        size_t r = fread(buf + n, 1, cap - 1 - n, f);
        n += r;
        if (r == 0)
            break;
    }
    int bad = ferror(f);
    fclose(f);
    if (bad) {
        free(buf);
        return mg_fail(err, MG_ERR_IO, path, 0, 0, "read error");
    }
    buf[n] = '\0';
    *out = buf;
    if (len)
        *len = n;
    return MG_OK;
}

static bool buf_reserve(mg_buf *b, size_t extra)
{
    if (b->failed)
        return false;
    if (b->len + extra + 1 <= b->cap)
        return true;
    size_t ncap = b->cap ? b->cap : 256;
    while (ncap < b->len + extra + 1)
        ncap *= 2;
    char *n = realloc(b->data, ncap);
    if (!n) {
        b->failed = true;
        return false;
    }
    b->data = n;
    b->cap = ncap;
    return true;
}

void mg_buf_append(mg_buf *b, const void *data, size_t len)
{
    if (!buf_reserve(b, len))
        return;
    memcpy(b->data + b->len, data, len);
    b->len += len;
    b->data[b->len] = '\0';
}

void mg_buf_printf(mg_buf *b, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(NULL, 0, fmt, ap);
    va_end(ap);
    if (n < 0 || !buf_reserve(b, (size_t)n))
        return;
    va_start(ap, fmt);
    vsnprintf(b->data + b->len, (size_t)n + 1, fmt, ap);
    va_end(ap);
    b->len += (size_t)n;
}

void mg_buf_free(mg_buf *b)
{
    free(b->data);
    b->data = NULL;
    b->len = b->cap = 0;
    b->failed = false;
}
