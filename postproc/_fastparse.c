/* Compiled fast path for the data block of a LAMMPS / LIGGGHTS text dump snapshot.
 *
 * Built by `make setup` (Makefile: gcc -O2 -shared -fPIC) into postproc/_fastparse.so and
 * loaded by postproc/readers.py through ctypes.  It only ever says "well formed, here are the
 * numbers" or "not plainly well formed" (nonzero return): every error message, with file,
 * snapshot and line, is made by the Python checking path, which re-reads the block.
 *
 * Rows end with '\n' (a '\r' before it is ignored); fields are separated by runs of ' ' or
 * '\t'; leading and trailing blanks on a row are allowed; blank lines (and blanks) at the very
 * end of the block are allowed, a blank line inside it is not.  Every row must have exactly
 * `ncol` fields.  Fields whose slot is >= 0 are converted to double and stored column-major,
 * the others are skipped unconverted (as pyarrow's include_columns does).
 *
 * Numbers: [+-]digits[.digits][(e|E)[+-]digits] (or [+-].digits...).  With at most 19
 * significant digits and a decimal exponent in [-22, 22] after moving the point, value =
 * mantissa * 10^e (or / 10^-e) is one correctly rounded IEEE operation when the mantissa is
 * < 2^53 (Clinger's fast path); anything else goes to strtod on a copy of the token.  Both
 * give the correctly rounded double, i.e. the same bits as pyarrow's / pandas' parsers
 * (tests/test_postproc_readers.py compares them bit for bit).  nan / inf / hex / any other
 * token is "not well formed".
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <math.h>

enum {
    FP_OK = 0,
    FP_TOO_FEW = 1,      /* a row with fewer than ncol fields (or a blank line inside) */
    FP_TOO_MANY = 2,     /* a row with more than ncol fields */
    FP_BAD_NUMBER = 3,   /* a kept field that is not a plain finite decimal number */
    FP_TOO_MANY_ROWS = 4 /* more rows than max_rows */
};

static const double POW10[23] = {
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11,
    1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

static inline int is_blank(char c) { return c == ' ' || c == '\t' || c == '\r'; }
static inline int is_sep(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

/* strtod on a copy of the token [start, stop): the slow path for long or extreme numbers. */
static int parse_with_strtod(const char *start, const char *stop, double *out)
{
    char token[80];
    size_t len = (size_t)(stop - start);
    if (len >= sizeof token) return FP_BAD_NUMBER;
    memcpy(token, start, len);
    token[len] = '\0';
    char *end;
    double value = strtod(token, &end);
    if (end != token + len || !isfinite(value)) return FP_BAD_NUMBER;
    *out = value;
    return FP_OK;
}

/* Parse one number starting at *pp (not blank) and advance *pp past it.  The caller
 * guarantees that a separator ('\n' at the latest) follows before the end of the buffer, so
 * the scans need no bounds checks. */
static inline int parse_number(const char **pp, double *out)
{
    const char *p = *pp, *start = p;
    int negative = (*p == '-');
    if (*p == '-' || *p == '+') ++p;
    uint64_t mantissa = 0;
    const char *digits = p;
    unsigned d;
    while ((d = (unsigned)(*p - '0')) < 10u) {
        mantissa = mantissa * 10u + d;
        ++p;
    }
    int n_digits = (int)(p - digits), exp10 = 0;
    if (*p == '.') {
        const char *fraction = ++p;
        while ((d = (unsigned)(*p - '0')) < 10u) {
            mantissa = mantissa * 10u + d;
            ++p;
        }
        exp10 = -(int)(p - fraction);
        n_digits += (int)(p - fraction);
    }
    if (n_digits == 0) return FP_BAD_NUMBER;
    if ((*p | 0x20) == 'e') {
        ++p;
        int e_negative = (*p == '-');
        if (*p == '-' || *p == '+') ++p;
        const char *e_digits = p;
        int e_value = 0;
        while ((d = (unsigned)(*p - '0')) < 10u) {
            if (e_value < 100000) e_value = e_value * 10 + (int)d;
            ++p;
        }
        if (p == e_digits) return FP_BAD_NUMBER;
        exp10 += e_negative ? -e_value : e_value;
    }
    if (!is_sep(*p)) return FP_BAD_NUMBER;
    *pp = p;
    /* up to 19 digits (leading zeros included) fit a uint64 exactly */
    if (n_digits > 19 || mantissa > (UINT64_C(1) << 53) || exp10 < -22 || exp10 > 22)
        return mantissa == 0 && n_digits <= 19 ? (*out = negative ? -0.0 : 0.0, FP_OK)
                                               : parse_with_strtod(start, p, out);
    double value = (double)mantissa;
    value = exp10 < 0 ? value / POW10[-exp10] : value * POW10[exp10];
    *out = negative ? -value : value;
    return FP_OK;
}

/* Number of rows in buf[0, len): lines up to the last non-blank character. */
int64_t fp_count_rows(const char *buf, int64_t len)
{
    int64_t k = len;
    while (k > 0 && is_sep(buf[k - 1])) --k;
    if (k == 0) return 0;
    int64_t rows = 1;
    const char *p = buf, *stop = buf + k;
    while ((p = memchr(p, '\n', (size_t)(stop - p))) != NULL) {
        ++rows;
        ++p;
    }
    return rows;
}

/* Parse rows in [p, end), where buf[end - 1] == '\n' or end is a padded copy. */
static int parse_span(const char *p, const char *end, int32_t ncol, const int32_t *slot,
                      int64_t max_rows, int32_t stop_at_max, double *out, int64_t *row_io,
                      const char **stop)
{
    int64_t row = *row_io;
    int rc = FP_OK;
    while (p < end) {
        if (row >= max_rows) {
            if (!stop_at_max) rc = FP_TOO_MANY_ROWS;
            break;
        }
        for (int32_t c = 0; c < ncol; ++c) {
            while (is_blank(*p)) ++p;
            if (*p == '\n') { rc = FP_TOO_FEW; goto done; }
            int32_t s = slot[c];
            if (s >= 0) {
                rc = parse_number(&p, &out[(int64_t)s * max_rows + row]);
                if (rc != FP_OK) goto done;
            } else {
                while (!is_sep(*p)) ++p;
            }
        }
        while (is_blank(*p)) ++p;
        if (*p != '\n') { rc = FP_TOO_MANY; break; }
        ++p;
        ++row;
    }
done:
    *row_io = row;
    *stop = p;
    return rc;
}

/* Parse the rows of buf[0, len) into out (column-major, out[slot * max_rows + row]).
 * slot[c] (c < ncol): output column of field c, or -1 to skip it.  With stop_at_max = 0 the
 * whole buffer must be rows (more than max_rows is an error); with 1 parsing stops after
 * max_rows rows and *consumed is the offset just past the last row's newline (or len).
 * On success *n_rows is the row count; on failure *bad_row is the 0-based row where parsing
 * stopped. */
int fp_parse_rows(const char *buf, int64_t len, int32_t ncol, const int32_t *slot,
                  int64_t max_rows, int32_t stop_at_max, double *out, int64_t *n_rows,
                  int64_t *bad_row, int64_t *consumed)
{
    int64_t k = len;
    while (k > 0 && is_sep(buf[k - 1])) --k;          /* blanks / blank lines at the end */
    int64_t last_nl = k;
    while (last_nl > 0 && buf[last_nl - 1] != '\n') --last_nl;   /* start of the last row */
    int64_t row = 0;
    const char *stop = buf;
    *n_rows = 0;
    *consumed = 0;
    int rc = parse_span(buf, buf + last_nl, ncol, slot, max_rows, stop_at_max, out, &row, &stop);
    *consumed = stop - buf;
    if (rc == FP_OK && stop == buf + last_nl && k > last_nl &&
        !(stop_at_max && row >= max_rows)) {          /* the last row, from a padded copy */
        size_t tail = (size_t)(k - last_nl);
        char small[1024];
        char *copy = tail + 1 <= sizeof small ? small : malloc(tail + 1);
        if (copy == NULL) { *bad_row = row; return FP_TOO_FEW; }
        memcpy(copy, buf + last_nl, tail);
        copy[tail] = '\n';
        rc = parse_span(copy, copy + tail + 1, ncol, slot, max_rows, stop_at_max, out, &row, &stop);
        if (copy != small) free(copy);
        *consumed = len;
    }
    *bad_row = row;
    if (rc == FP_OK) *n_rows = row;
    return rc;
}
