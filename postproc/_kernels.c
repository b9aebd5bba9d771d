/* Compiled per-contact / per-particle loops of the analysis (the hot path of `analyse`).
 *
 * Built by `make setup` (Makefile) into postproc/_kernels.so and loaded by postproc/kernels.py
 * through ctypes.  Each function is the loop form of a numpy function that stays the readable
 * reference (named below); tests/test_postproc_kernels.py runs both on the same inputs and
 * compares them bit for bit.  Without the library, or with POSTPROC_KERNELS=numpy, the numpy
 * functions run instead.
 *
 * Arrays are C-contiguous float64 / int64; (m, 3) means row-major m x 3.  The exceptions are
 * the per-particle positions and minor axes, (n, 3) in either layout: element (p, a) is at
 * v[p * rs + a * cs] (row-major: rs = 3, cs = 1; column-major, as the parser's column block
 * and the particle table use: rs = 1, cs = n), so neither is ever copied to change layout.
 * Indices are trusted: the Python side has checked 0 <= index < n before calling.
 */
#include <math.h>
#include <stdint.h>
#include <string.h>

#define DEG_PER_RAD 57.29577951308232   /* 180 / pi, the same double as numpy.degrees uses */

/* round half to even, as numpy.round (and nearbyint in the default rounding mode), without a
 * library call: adding and subtracting 1.5 * 2^52 rounds |x| < 2^51 to an integer in the
 * current (round-to-nearest-even) mode; larger |x| are integers already. */
static inline double round_half_even(double x)
{
    const double shifter = 6755399441055744.0;   /* 1.5 * 2^52 */
    if (!(fabs(x) < 2251799813685248.0)) return x;   /* 2^51; NaN passes through */
    double t = x + shifter;        /* not folded away: C compilers keep IEEE semantics */
    return t - shifter;
}

/* ---- geometry.minimum_image + pipeline.contacts_from_snapshot --------------------------
 * branch[k] = minimum image of pos[jj[k]] - pos[ii[k]] (orthogonal box: per periodic axis
 * d -= L round(d / L); triclinic: z, then y, then x, s = round(d_k / h_kk), d -= s h[:, k]),
 * with round = round-half-even as numpy.round; in 2D (dim == 2) z is set to 0.  pos: (n, 3)
 * with strides (rs, cs) (see the top).  normal[k] =
 * branch[k] / |branch[k]|, dist[k] = |branch[k]|.  h: (3, 3) row-major box matrix (columns =
 * edge vectors); periodic: 3 flags; triclinic: 0/1.  With radius != NULL also the lever
 * arms of the 'radius' convention, lever_i = R_i n and lever_j = -R_j n ((m, 3) each). */
void pk_branch_vectors(int64_t m, const int64_t *ii, const int64_t *jj, const double *pos,
                       int64_t rs, int64_t cs, const double *h, const uint8_t *periodic,
                       int32_t triclinic, int32_t dim,
                       double *branch, double *normal, double *dist, const double *radius,
                       double *lever_i, double *lever_j)
{
    for (int64_t k = 0; k < m; ++k) {
        const double *pi = pos + rs * ii[k], *pj = pos + rs * jj[k];
        double d[3] = {pj[0] - pi[0], pj[cs] - pi[cs], pj[2 * cs] - pi[2 * cs]};
        if (!triclinic) {
            for (int a = 0; a < 3; ++a) {
                double L = h[4 * a];
                if (periodic[a] && L > 0) d[a] -= L * round_half_even(d[a] / L);
            }
        } else {
            for (int a = 2; a >= 0; --a) {
                double hkk = h[4 * a];
                if (!periodic[a] || !(hkk > 0)) continue;
                double s = round_half_even(d[a] / hkk);
                d[0] -= s * h[a];
                d[1] -= s * h[3 + a];
                d[2] -= s * h[6 + a];
            }
        }
        if (dim == 2) d[2] = 0.0;
        double r = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        double *b = branch + 3 * k, *nv = normal + 3 * k;
        b[0] = d[0]; b[1] = d[1]; b[2] = d[2];
        nv[0] = d[0] / r; nv[1] = d[1] / r; nv[2] = d[2] / r;
        dist[k] = r;
        if (radius != NULL) {
            double ri = radius[ii[k]], rj = -radius[jj[k]];
            double *li = lever_i + 3 * k, *lj = lever_j + 3 * k;
            li[0] = ri * nv[0]; li[1] = ri * nv[1]; li[2] = ri * nv[2];
            lj[0] = rj * nv[0]; lj[1] = rj * nv[1]; lj[2] = rj * nv[2];
        }
    }
}

/* ---- stress.accumulate_stress --------------------------------------------------------
 * sig[p] = (1 / vol[p]) * (sum over contacts with ii = p of f (x) lever_i
 *                          - sum over contacts with jj = p of f (x) lever_j),
 * component [a, b] = f_a lever_b, a, b < dim; force/lever: (m, 3); sig: (n, dim, dim).  The
 * i-terms are added in contact order, then the j-terms (the order of numpy.bincount over the
 * concatenated indices), so the sums are bit-identical to the numpy reference.
 * n_loaded[p] (if not NULL) = number of contacts of p whose force is not exactly zero.
 * With lever_i == NULL the levers are the 'radius' convention, formed here from the unit
 * normals (m, 3) and radii (n,) exactly as pk_branch_vectors forms them (lever_i = R_i n,
 * lever_j = (-R_j) n, the same bits), so they are never stored.
 *
 * scatter_side is one side of the scatter: sig[idx[k]] += sign * f_k (x) l_k over all contacts,
 * with l_k the stored lever (lever != NULL) or r_scale * radius[idx[k]] * n_k.  Inlined with dim
 * a constant (2 or 3), so the component loops unroll; the additions per element keep their order. */
static inline __attribute__((always_inline)) void
scatter_side(int64_t m, const int dim, const int64_t *idx, const double *force,
             const double *lever, const double *normal, const double *radius, double r_scale,
             int negate, double *sig)
{
    const int dd = dim * dim;
    for (int64_t k = 0; k < m; ++k) {
        const double *f = force + 3 * k;
        double l[3];
        if (lever != NULL) { l[0] = lever[3 * k]; l[1] = lever[3 * k + 1]; l[2] = lever[3 * k + 2]; }
        else {
            double r = r_scale * radius[idx[k]];      /* r_scale = +-1: exact, as R n / (-R) n */
            const double *nv = normal + 3 * k;
            l[0] = r * nv[0]; l[1] = r * nv[1]; l[2] = r * nv[2];
        }
        double *s = sig + dd * idx[k];
        for (int a = 0; a < dim; ++a)
            for (int b = 0; b < dim; ++b) {
                double t = f[a] * l[b];
                s[a * dim + b] += negate ? -t : t;
            }
    }
}

void pk_accumulate_stress(int64_t n, int64_t m, int32_t dim, const int64_t *ii,
                          const int64_t *jj, const double *force, const double *lever_i,
                          const double *lever_j, const double *vol, double *sig,
                          int64_t *n_loaded, const double *normal, const double *radius)
{
    int32_t dd = dim * dim;
    memset(sig, 0, (size_t)n * (size_t)dd * sizeof(double));
    if (dim == 2) {
        scatter_side(m, 2, ii, force, lever_i, normal, radius, 1.0, 0, sig);
        scatter_side(m, 2, jj, force, lever_j, normal, radius, -1.0, 1, sig);
    } else {
        scatter_side(m, 3, ii, force, lever_i, normal, radius, 1.0, 0, sig);
        scatter_side(m, 3, jj, force, lever_j, normal, radius, -1.0, 1, sig);
    }
    for (int64_t p = 0; p < n; ++p) {
        double *s = sig + dd * p;
        for (int c = 0; c < dd; ++c) s[c] /= vol[p];
    }
    if (n_loaded != NULL) {
        memset(n_loaded, 0, (size_t)n * sizeof(int64_t));
        for (int64_t k = 0; k < m; ++k) {
            const double *f = force + 3 * k;
            if (f[0] != 0 || f[1] != 0 || f[2] != 0) { ++n_loaded[ii[k]]; ++n_loaded[jj[k]]; }
        }
    }
}

/* ---- stress.principal_symmetric (2D) + stress._axis_shift_2d ---------------------------
 * For each tensor [[a, b], [c, e]] = sig[p] (n, 2, 2): the eigenvalues of the symmetric part
 * (s = (b + c)/2), sigma1 = mean + r, sigma2 = mean - r with mean = (a + e)/2, h = (a - e)/2,
 * r = sqrt(h^2 + s^2); the minor axis (unit, direction angle in (0, 180] deg) from the
 * half-angle formulas (no trigonometry, see stress.minor_axis_2d); the antisymmetric ratio
 * |b - c| / sqrt(2) / |sig|; the axis shift (1 - |cos| to the unsymmetrised tensor's lower
 * real eigenvector, NaN when that eigenvalue is complex); the anisotropy A = (sigma1 -
 * sigma2) / (sigma1 + sigma2) and near_iso[p] = |sigma1 - sigma2| <= iso_tol (|sigma1| +
 * |sigma2|).  A zero tensor gets sigma1 = sigma2 = 0, NaN A / axis / asym / shift,
 * near_iso[p] = 1 and zero[p] = 1.  axis: (n, 3) with strides (rs, cs) (see the top). */
static inline void minor_axis_2d(double h, double s, double r, double *ux, double *uy)
{
    if (r == 0) { *ux = 0.0; *uy = 1.0; return; }
    if (h >= 0) {
        double y = sqrt((r + h) / (2 * r));
        *uy = y;
        *ux = -s / (2 * r * y);
    } else {
        double x = sqrt((r - h) / (2 * r));
        *ux = s >= 0 ? -x : x;      /* s = 0: the axis angle is 180 deg, (-1, 0) */
        *uy = fabs(s) / (2 * r * x);
    }
}

void pk_principal_2d(int64_t n, const double *sig, double iso_tol, double *sigma1,
                     double *sigma2, double *anisotropy, uint8_t *near_iso, double *axis,
                     int64_t rs, int64_t cs, double *asym, double *shift, uint8_t *zero)
{
    const double nan = NAN, rhalf = 0.7071067811865476;
    for (int64_t p = 0; p < n; ++p) {
        const double *t = sig + 4 * p;
        double a = t[0], b = t[1], c = t[2], e = t[3];
        double *ax = axis + rs * p;
        if (a == 0 && b == 0 && c == 0 && e == 0) {
            sigma1[p] = 0.0; sigma2[p] = 0.0;
            anisotropy[p] = nan; near_iso[p] = 1;
            ax[0] = nan; ax[cs] = nan; ax[2 * cs] = nan;
            asym[p] = nan; shift[p] = nan; zero[p] = 1;
            continue;
        }
        zero[p] = 0;
        double s = 0.5 * (b + c), mean = 0.5 * (a + e), h = 0.5 * (a - e);
        double r = sqrt(h * h + s * s);
        double s1 = mean + r, s2 = mean - r;
        sigma1[p] = s1;
        sigma2[p] = s2;
        anisotropy[p] = (s1 - s2) / (s1 + s2);
        near_iso[p] = fabs(s1 - s2) <= iso_tol * (fabs(s1) + fabs(s2));
        double ux, uy;
        minor_axis_2d(h, s, r, &ux, &uy);
        ax[0] = ux; ax[cs] = uy; ax[2 * cs] = 0.0;
        asym[p] = fabs(b - c) * rhalf / sqrt(a * a + e * e + b * b + c * c);
        /* lower real eigenvalue of the unsymmetrised tensor and its eigenvector */
        double disc = h * h + b * c;
        if (!(disc >= 0)) { shift[p] = nan; continue; }
        double lam = mean - sqrt(disc);
        double pp = lam - a, q = lam - e;
        double n1 = b * b + pp * pp, n2 = q * q + c * c;
        double vx, vy, nv;
        if (n1 >= n2) { vx = b; vy = pp; nv = sqrt(n1); }
        else { vx = q; vy = c; nv = sqrt(n2); }
        if (nv == 0) shift[p] = 1.0 - (a <= e ? fabs(ux) : fabs(uy));   /* already diagonal */
        else shift[p] = 1.0 - fabs(vx * ux + vy * uy) / nv;
    }
}

/* ---- angles.contact_angles_2d ----------------------------------------------------------
 * Per contact k (i = ii[k], j = jj[k]), with the unit normal n (i -> j, (m, 3)) and the minor
 * axes (n, 3):  beta_i = signed acute angle from n to the axis of i, counter-clockwise
 * positive, in [-90, 90); beta_j = minus the same for j (measured clockwise from -n);
 * delta = |beta_i + beta_j| folded to [0, 90]; alpha = max(|beta_i|, |beta_j|); degrees.
 * beta of a particle without axes (has_axes[p] == 0) is NaN, delta and alpha are NaN unless
 * both betas are defined.  fn = -f . n (compressive positive), ft = |f + fn n|.
 *
 * Two passes around numpy's vectorised arctan (kernels.contact_angles_2d calls them):
 * tan has period 180 deg, so atan(cross / dot) is the line angle already, in [-90, 90]
 * (dot = 0 gives +-inf, atan +-90).  pk_angle_tangents writes tan_i = (n x u_i) / (n . u_i)
 * and tan_j likewise (NaN without axes; axis: (n, 3) with strides (rs, cs)), plus fn and ft;
 * numpy.arctan turns them into radians in place (vectorised: on the 590 k-contact supercell the
 * two passes and arctan take 27-33 ms against 57 ms for one loop with two libm atan calls per
 * contact; and the same function as the numpy reference angles.line_angle_2d);
 * pk_angle_finish converts to
 * degrees, folds +90 to -90, flips the sign of beta_j and forms delta and alpha. */
static inline double line_tangent(double nx, double ny, double ux, double uy)
{
    return (nx * uy - ny * ux) / (nx * ux + ny * uy);
}

void pk_angle_tangents(int64_t m, const int64_t *ii, const int64_t *jj, const double *normal,
                       const double *axis, int64_t rs, int64_t cs, const uint8_t *has_axes,
                       const double *force, double *tan_i, double *tan_j, double *fn, double *ft)
{
    const double nan = NAN;
    for (int64_t k = 0; k < m; ++k) {
        const double *nv = normal + 3 * k;
        int64_t i = ii[k], j = jj[k];
        tan_i[k] = has_axes[i] ? line_tangent(nv[0], nv[1], axis[rs * i], axis[rs * i + cs]) : nan;
        tan_j[k] = has_axes[j] ? line_tangent(nv[0], nv[1], axis[rs * j], axis[rs * j + cs]) : nan;
        if (fn != NULL) {
            const double *f = force + 3 * k;
            double fnk = -(f[0] * nv[0] + f[1] * nv[1] + f[2] * nv[2]);
            double tx = f[0] + fnk * nv[0], ty = f[1] + fnk * nv[1], tz = f[2] + fnk * nv[2];
            fn[k] = fnk;
            ft[k] = sqrt(tx * tx + ty * ty + tz * tz);
        }
    }
}

/* beta_i / beta_j hold atan(tan_i), atan(tan_j) in radians on entry, degrees on return. */
void pk_angle_finish(int64_t m, double *beta_i, double *beta_j, double *delta, double *alpha)
{
    const double nan = NAN;
    for (int64_t k = 0; k < m; ++k) {
        double bi = beta_i[k] * DEG_PER_RAD, bj = beta_j[k] * DEG_PER_RAD;
        if (bi >= 90.0) bi -= 180.0;
        if (bj >= 90.0) bj -= 180.0;
        bj = -bj;
        beta_i[k] = bi; beta_j[k] = bj;
        if (bi == bi && bj == bj) {          /* both defined */
            double s = fabs(bi + bj);
            delta[k] = s > 90.0 ? 180.0 - s : s;
            alpha[k] = fmax(fabs(bi), fabs(bj));
        } else {
            delta[k] = nan; alpha[k] = nan;
        }
    }
}

/* ---- cdfs.fine_counts ------------------------------------------------------------------
 * Histogram of the finite values on the sorted grid edges e[0..n_edges-1] (almost uniform):
 * counts[k] += #{e[k-1] < v <= e[k]}, k = 0 underflow, k = n_edges overflow, i.e. k =
 * searchsorted(e, v, 'left').  As cdfs._edge_index: the index from the grid step, clipped,
 * then one comparison with each neighbouring edge.  counts: (n_edges + 1,) int64, not zeroed
 * here (one call per block of values adds to it).  With mask != NULL only values whose mask is
 * nonzero count; with take_abs |v| is binned. */
void pk_fine_counts(int64_t m, const double *values, const uint8_t *mask, int32_t take_abs,
                    const double *e, int64_t n_edges, int64_t *counts)
{
    double e0 = e[0], inv_h = 1.0 / ((e[n_edges - 1] - e0) / (double)(n_edges - 1));
    for (int64_t k = 0; k < m; ++k) {
        if (mask != NULL && !mask[k]) continue;
        double v = take_abs ? fabs(values[k]) : values[k];
        if (!isfinite(v)) continue;
        double kf = ceil((v - e0) * inv_h);
        int64_t idx = kf < 0 ? 0 : (kf > (double)n_edges ? n_edges : (int64_t)kf);
        if (idx >= 1 && e[idx - 1] >= v) --idx;            /* e[k-1] >= v: one step left */
        if (idx < n_edges && e[idx] < v) ++idx;             /* e[k] < v: one step right */
        ++counts[idx];
    }
}
