"""Pair statistics P1-P2: misalignment delta and screening angle alpha.

P2 feels -f1 and two forces at theta2', theta3' measured *clockwise* from its outward normal
towards P1, so its inclination beta2 is given by the same single-disk function of
(theta2', theta3'), measured clockwise from the reversed normal.  P1's sigma_2 axis is at beta1
(counter-clockwise) and P2's at -beta2 in the same frame, hence

    delta = |beta1 + beta2|  folded to [0, 90]  (180 - |.| when |.| > 90),
    alpha = max(|beta1|, |beta2|).

P1 and P2 share the contact force f1 and therefore the sign of c: both swap their axes together
when c < 0 (delta is unchanged, alpha -> 90 - min(|beta1|, |beta2|)).  Each (P1, P2) pair of
admissible configurations of the same sign has equal weight.

Region rules (angle constraint on): for P1 at (theta2, theta3) the admissible P2 configurations
are the single-disk set intersected with {theta2' >= 180 - theta2} and
{theta3' <= 540 - theta3} (see :func:`ifc.constraints.pair_bounds`).

Two methods give the same histograms:

* :func:`pair_histograms_bruteforce` -- a plain loop over P1 configurations, each against all
  P2 configurations (the 4D grid); the reference for tests.
* :func:`pair_histograms_exact` -- every P1 configuration's allowed P2 set is a lower bound on
  the theta2' index and an upper bound on the theta3' index, so P1 configurations fall into
  classes (lower, upper) and the beta2 histogram of every class is a 2D suffix/prefix sum over
  (theta2', theta3') buckets.  alpha then follows exactly from cumulative sums over |beta| bins
  (identical integer counts to the brute force).  delta (``delta_method="exact"``, default):
  every P1 counts against its allowed P2 set: {theta2' >= L} (RI), {theta3' <= U} (RIII), all
  P2 (RII), and for RIV the inclusion-exclusion |A & B| = |A| + |B| - |all| + |D| with the
  corner D = {theta2' < L, theta3' > U}.  beta is snapped to 2**-24 deg, so with W = bin width
  x 2**24 every beta * 2**24 = n W + r splits exactly into a bin label n and a remainder
  0 <= r < W, and beta1 + beta2 = (n1 + n2 + carry) W + (r1 + r2 - carry W) with
  carry = [r1 + r2 >= W]: the delta bin of a pair needs only n1 + n2, the carry and the ties
  r1 + r2 in {0, W}.  For a P1 against a set S sorted by r, the carry partners are the
  suffix {r2 >= W - r1} found by binary search, so the carry counts are exact prefix label
  counts (:func:`_lattice_term`, :func:`_prefix_label_counts`: per-query tables, or block
  prefixes with one (L, L) product and the few pairs inside a block listed, whichever a cost
  model says is cheaper; no BLAS).  The RIV corner, a different prefix of S for every P1,
  uses (prefix, remainder bucket, label) tables and lists and compares only the partners in the
  bucket of W - r1 (:func:`_lattice_prefix_term`).  The counts equal the brute force exactly
  (tested).  beta off that lattice falls back to 2 x (#delta bins) binary searches per
  P1 in sorted beta arrays (:func:`_delta_all_A_B_sorted` and the D table).
  ``delta_method="fft"`` is a faster approximation: beta is spread cloud-in-cell onto a fine
  axis grid of width ``delta_resolution`` and the class-wise circular convolutions are summed
  with FFTs; its total-variation error against the exact histogram is measured in the README.

Inputs are :class:`PairSamples` (one sign of c at a time).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .constraints import TOL_DEG, pair_bounds

DEFAULT_DELTA_RESOLUTION = 0.05
#: P1 configurations per vectorised block in the exact delta counting (memory ~ 89 x 8 B each)
P1_CHUNK = 16384


@dataclass(frozen=True)
class PairSamples:
    """Admissible single-disk configurations of one sign of c, with defined beta.

    theta2, theta3 : degrees, shape (N,)
    beta           : signed inclination in (-90, 90] after the c-sign rule, shape (N,)
    grid           : the 1D angle grid the configurations live on, shape (n,)
    region_rules   : apply the RI-RIV bounds (angle constraint on)
    """

    theta2: np.ndarray
    theta3: np.ndarray
    beta: np.ndarray
    grid: np.ndarray
    region_rules: bool

    def __post_init__(self):
        if np.isnan(self.beta).any():
            raise ValueError("PairSamples.beta contains NaN: degenerate points must be excluded first")


def angle_bin_index(x: np.ndarray, bin_width: float, n_bins: int) -> np.ndarray:
    """Bin index floor(x / bin_width) clipped to [0, n_bins-1] (x = 90 goes to the last bin)."""
    return np.clip(np.floor(np.asarray(x) / bin_width).astype(np.int64), 0, n_bins - 1)


def misalignment(beta1, beta2):
    """delta = |beta1 + beta2| folded to [0, 90] (degrees, elementwise)."""
    s = np.abs(np.asarray(beta1) + np.asarray(beta2))
    return np.where(s > 90.0, 180.0 - s, s)


def screening_angle(beta1, beta2):
    """alpha = max(|beta1|, |beta2|) (degrees, elementwise)."""
    return np.maximum(np.abs(beta1), np.abs(beta2))


def _n_bins(bin_width: float) -> int:
    n = 90.0 / bin_width
    if abs(n - round(n)) > 1e-9:
        raise ValueError(f"angle bin width must divide 90, got {bin_width}")
    return int(round(n))


def pair_histograms_bruteforce(samples: PairSamples, bin_width: float = 1.0):
    """Reference 4D loop: for every P1 configuration, all admissible P2 configurations.

    Returns (delta_counts, alpha_counts), int64 arrays of shape (90/bin_width,).
    """
    nb = _n_bins(bin_width)
    d_counts = np.zeros(nb, np.int64)
    a_counts = np.zeros(nb, np.int64)
    t2, t3, b = samples.theta2, samples.theta3, samples.beta
    lo, hi = pair_bounds(t2, t3)
    for p in range(t2.size):
        if samples.region_rules:
            allowed = (t2 >= lo[p] - TOL_DEG) & (t3 <= hi[p] + TOL_DEG)
            b2 = b[allowed]
        else:
            b2 = b
        d_counts += np.bincount(angle_bin_index(misalignment(b[p], b2), bin_width, nb), minlength=nb)
        a_counts += np.bincount(angle_bin_index(screening_angle(b[p], b2), bin_width, nb), minlength=nb)
    return d_counts, a_counts


def _classes(samples: PairSamples):
    """Class buckets: P1 class (ci, cj) and P2 bucket (bi, bj) with P2 allowed for P1 iff
    bi >= ci and bj <= cj.  Returns (ci, cj, bi, bj, nI, nJ), int arrays of shape (N,)."""
    N = samples.theta2.size
    if not samples.region_rules or N == 0:
        z = np.zeros(N, np.int64)
        return z, z, z, z, 1, 1
    g = samples.grid
    i2 = np.searchsorted(g, samples.theta2 - TOL_DEG / 2)  # grid indices of P2 (exact grid values)
    i3 = np.searchsorted(g, samples.theta3 - TOL_DEG / 2)
    lo, hi = pair_bounds(samples.theta2, samples.theta3)
    iL = np.searchsorted(g, lo - TOL_DEG, side="left")  # first index with g >= lo - tol
    jU = np.searchsorted(g, hi + TOL_DEG, side="right") - 1  # last index with g <= hi + tol
    ia, jb = i2.min(), i3.max()
    iL = np.maximum(iL, ia)  # bounds below the set's own range do not bind
    jU = np.minimum(jU, jb)
    ib, ja = iL.max(), jU.min()
    nI, nJ = int(ib - ia + 1), int(jb - ja + 1)
    ci, cj = iL - ia, jU - ja
    # i2 >= iL  <=>  min(i2, ib) >= iL  (iL <= ib);   i3 <= jU  <=>  max(i3, ja) <= jU  (ja <= jU)
    bi = np.minimum(i2, ib) - ia
    bj = np.maximum(i3, ja) - ja
    return ci, cj, bi, bj, nI, nJ


def pair_histograms_exact(
    samples: PairSamples,
    bin_width: float = 1.0,
    delta_resolution: float = DEFAULT_DELTA_RESOLUTION,
    return_fine: bool = False,
    delta_method: str | None = "exact",
):
    """Fast pair histograms via class prefix sums (see module docstring).

    Returns (delta_counts, alpha_counts) as arrays of shape (90/bin_width,) -- alpha int64 exact,
    delta float64 (exact integer counts for delta_method="exact", cloud-in-cell weights for
    "fft", None for delta_method=None: alpha only); delta_resolution is used by "fft" only.
    With ``return_fine`` (fft) also returns the fine delta weights of shape (M/2,) at
    delta = (k + 1/2) * delta_resolution.
    """
    nb = _n_bins(bin_width)
    M = 180.0 / delta_resolution
    r = bin_width / delta_resolution
    if abs(M - round(M)) > 1e-9 or abs(r - round(r)) > 1e-9 or round(M) % 2:
        raise ValueError("delta_resolution must divide the angle bin width and 90 degrees")
    M, r = int(round(M)), int(round(r))
    N = samples.theta2.size
    d_counts = np.zeros(nb)
    a_counts = np.zeros(nb, np.int64)
    if N == 0:
        return (d_counts, a_counts, np.zeros(M // 2)) if return_fine else (d_counts, a_counts)
    ci, cj, bi, bj, nI, nJ = _classes(samples)
    beta = samples.beta
    m = angle_bin_index(np.abs(beta), bin_width, nb)  # |beta| bin

    # ---- alpha: exact integer counts --------------------------------------------------------
    # P2 |beta| histograms per bucket, turned into per-class histograms by suffix/prefix sums
    Sa = np.bincount((bi * nJ + bj) * nb + m, minlength=nI * nJ * nb).reshape(nI, nJ, nb)
    Sa = np.flip(np.cumsum(np.flip(Sa, 0), 0), 0).cumsum(1)  # class (ci, cj) sums
    Ga = np.bincount((ci * nJ + cj) * nb + m, minlength=nI * nJ * nb).reshape(nI, nJ, nb)
    CSa = Sa.cumsum(2)  # P2 with |beta| bin <= m
    CGa_lt = Ga.cumsum(2) - Ga  # P1 with |beta| bin < m
    a_counts = (Ga * CSa + Sa * CGa_lt).sum((0, 1)).astype(np.int64)

    if delta_method is None:
        return (None, a_counts, None) if return_fine else (None, a_counts)
    if delta_method == "exact":
        d_counts = _delta_counts_sorted(beta, ci, cj, bi, bj, nI, nJ, np.linspace(0, 90, nb + 1))
        return (d_counts, a_counts, None) if return_fine else (d_counts, a_counts)
    if delta_method != "fft":
        raise ValueError(f"delta_method must be 'exact', 'fft' or None, got {delta_method!r}")
    import scipy.fft  # noqa: PLC0415  (only the fft method needs it)

    # cloud-in-cell weights on fine axis nodes q_k = (k + 1/4) w (mod 180): a beta value splits
    # linearly between its two neighbouring nodes, so sums of two node positions are
    # (K + 1/2) w and never fall on a delta bin edge
    u = beta / delta_resolution - 0.25
    k0 = np.floor(u).astype(np.int64)
    frac = u - k0
    k_lo, k_hi = np.mod(k0, M), np.mod(k0 + 1, M)
    # ---- delta: circular convolution on the fine axis grid, one FFT per class row ----------
    order2 = np.lexsort((bj, bi))
    acc = np.zeros(M // 2 + 1, dtype=complex)
    running = np.zeros((nJ, M))  # suffix sum over bi >= current row
    p2_rows = np.split(order2, np.searchsorted(bi[order2], np.arange(1, nI)))
    order1 = np.argsort(ci, kind="stable")
    p1_rows = np.split(order1, np.searchsorted(ci[order1], np.arange(1, nI)))
    for row in range(nI - 1, -1, -1):
        sel2 = p2_rows[row]
        if sel2.size:
            running += _cic(bj[sel2], k_lo[sel2], k_hi[sel2], frac[sel2], nJ, M)
        sel1 = p1_rows[row]
        if sel1.size == 0:
            continue
        S_row = np.cumsum(running, axis=0)  # prefix over bj <= cj
        G_row = _cic(cj[sel1], k_lo[sel1], k_hi[sel1], frac[sel1], nJ, M)
        used = np.unique(cj[sel1])
        acc += (scipy.fft.rfft(G_row[used], axis=1) * scipy.fft.rfft(S_row[used], axis=1)).sum(0)
    fine_sum = scipy.fft.irfft(acc, n=M)  # weight at beta1 + beta2 = (K + 1/2) w, K = 0..M-1
    # fold: s = (K + 1/2) w in (0, 180) -> delta = min(s, 180 - s); node K and M-1-K coincide
    K = np.arange(M)
    d_fine_idx = np.minimum(K, M - 1 - K)  # delta = (d + 1/2) w in (0, 90)
    fine = np.bincount(d_fine_idx, weights=fine_sum, minlength=M // 2)
    d_counts = np.bincount(np.arange(M // 2) // r, weights=fine, minlength=nb)
    if return_fine:
        return d_counts, a_counts, fine
    return d_counts, a_counts


def _term_counts(vals, b1, e, lookup, n_set):
    """Delta bin counts, summed over a group of P1 configurations, against one P2 set S.

    vals   : sorted beta2 of S, shape (n,)
    b1     : beta1 of the P1 group, shape (n1,)
    e      : interior delta edges, shape (nb-1,)
    lookup : function (pos (nb-1, n1) int) -> #(S elements among the first pos in beta order
             that the P1 counts), or None for "all of S"
    n_set  : per-P1 size of S, shape (n1,)
    delta < e  <=>  beta2 + 180 k lies in (-e - beta1, e - beta1) for some k in {-1, 0, 1};
    a threshold x = x' + 180 k with x' in (-90, 90] counts (k+1) |S| + #(beta2 < x').
    Returns float (nb,).  P1 are processed in chunks of :data:`P1_CHUNK` to bound memory.
    """
    if b1.size > P1_CHUNK:
        out = np.zeros(e.size + 1)
        for lo in range(0, b1.size, P1_CHUNK):
            sl = slice(lo, lo + P1_CHUNK)
            sub = None if lookup is None else (lambda pos, sl=sl: lookup(pos, sl))
            out += _term_counts(vals, b1[sl], e, sub, n_set[sl])
        return out
    counts = []
    for x, side in ((e[:, None] - b1[None, :], "left"), (-e[:, None] - b1[None, :], "right")):
        k = np.ceil((x - 90.0) / 180.0)
        pos = np.searchsorted(vals, (x - 180.0 * k).ravel(), side=side).reshape(x.shape)
        counts.append((k + 1) * n_set[None, :] + (pos if lookup is None else lookup(pos)))
    below = counts[0] - counts[1]  # #(delta < e), (nb-1, n1)
    first = below[0]
    last = n_set - below[-1]
    mid = np.diff(below, axis=0).sum(1)
    return np.concatenate([[first.sum()], mid, [last.sum()]]).astype(float)


def _delta_counts_sorted(beta, ci, cj, bi, bj, nI, nJ, edges):
    """Exact delta bin counts (pair_histograms_exact, delta_method="exact").

    Allowed P2 of a P1 in class (ci, cj): A(ci) & B(cj) with A = {bi >= ci}, B = {bj <= cj}.
    P1 with no theta3' bound (cj = nJ-1) count against A(ci) alone, P1 with no theta2' bound
    (ci = 0) against B(cj) alone, and the rest (region RIV) by inclusion-exclusion
    |A & B| = |A| + |B| - |all| + |D|, D = {bi < ci, bj > cj} (P2 in the RIV-like corner).
    With beta on the 2**-24 deg lattice and uniform bins (always, for the model's samples) the
    four terms are counted by :func:`_lattice_terms`.  Otherwise (fallback) A, B and 'all' are
    sorted beta arrays (one binary search per threshold) and D needs the prefix-sum table
    C[pos, c] = #(first pos of D's candidates in beta order with bj > c).
    Shapes: per-sample int arrays (N,); edges (nb+1,).  Returns float counts (nb,).
    """
    nb = edges.size - 1
    e = edges[1:-1]
    out = np.zeros(nb)
    bw = edges[1] - edges[0]
    lat = _lattice(beta, bw) if np.array_equal(edges, np.arange(nb + 1) * bw) else None
    if lat is not None:
        acc = _LatticeAcc(nb)
        _lattice_terms(acc, lat, np.argsort(lat[1], kind="stable"), ci, cj, bi, bj, nJ)
        return acc.delta_counts()
    order = np.argsort(beta, kind="stable")
    b_sorted, bi_s, bj_s = beta[order], bi[order], bj[order]
    full_i, full_j = ci == 0, cj == nJ - 1
    # descending beta1 inside each group: ascending thresholds, faster binary search
    by_beta = np.argsort(-beta, kind="stable")

    def groups(key, mask):
        idx = by_beta[mask[by_beta]]
        kk = key[idx]
        o = np.argsort(kk, kind="stable")
        idx, kk = idx[o], kk[o]
        cuts = np.flatnonzero(np.diff(kk)) + 1
        return [(int(key[g[0]]), g) for g in np.split(idx, cuts) if g.size]

    out += _delta_all_A_B_sorted(beta, b_sorted, bi_s, bj_s, ci, cj, full_i, full_j, e, groups)
    # D(ci, cj) for RIV: candidates bi < ci (and bj > 0), table over bj thresholds
    for c, p1 in groups(ci, ~full_i & ~full_j):
        cand = (bi_s < c) & (bj_s > 0)
        vals = b_sorted[cand]
        table = np.zeros((vals.size + 1, nJ), np.int32)
        table[np.arange(1, vals.size + 1), bj_s[cand]] = 1
        np.cumsum(table, axis=0, out=table)
        # C[pos, c] = #(bj > c) = total(pos) - #(bj <= c)
        table = table.sum(1, keepdims=True) - np.cumsum(table, axis=1)
        col = cj[p1]
        n_set = table[-1, col].astype(float)
        out += _term_counts(vals, beta[p1], e, lambda pos, sl=slice(None): table[pos, col[None, sl]], n_set)  # noqa: B023  (called here)
    return out


def _delta_all_A_B_sorted(beta, b_sorted, bi_s, bj_s, ci, cj, full_i, full_j, e, groups):
    """The 'all', A(ci) and B(cj) terms of :func:`_delta_counts_sorted` by binary searches
    (the fallback when beta is not on the 2**-24 deg lattice)."""
    out = np.zeros(e.size + 1)
    by_beta = np.argsort(-beta, kind="stable")
    # 'all': P1 with no bound at all (+1) and RIV (-1)
    for sgn, mask in ((1.0, full_i & full_j), (-1.0, ~full_i & ~full_j)):
        p1 = by_beta[mask[by_beta]]
        if p1.size:
            out += sgn * _term_counts(b_sorted, beta[p1], e, None, np.full(p1.size, beta.size))
    # A(ci): P1 with a theta2' bound only, and RIV
    for c, p1 in groups(ci, ~full_i):
        vals = b_sorted[bi_s >= c]
        out += _term_counts(vals, beta[p1], e, None, np.full(p1.size, vals.size))
    # B(cj): P1 with a theta3' bound only, and RIV
    for c, p1 in groups(cj, ~full_j):
        vals = b_sorted[bj_s <= c]
        out += _term_counts(vals, beta[p1], e, None, np.full(p1.size, vals.size))
    return out


# ---- exact delta by the 2**-24 deg lattice: bucketed carry counts + enumerated band --------
#: beta (degrees) times this is an integer for every snapped beta (ifc.equilibrium.snap_angle)
LATTICE_PER_DEG = 2.0**24


def _lattice(beta, bin_width):
    """Split beta exactly as beta * 2**24 = n * W + r with W = bin_width * 2**24.

    Returns (n, r, W): n int64 (N,) in [-90/bin_width, 90/bin_width], r int64 (N,) in [0, W),
    W int; or None when beta or bin_width is not on the 2**-24 deg lattice (then the binary
    search fallback is used).  With this split beta1 + beta2 = (n1 + n2 + carry) W + rest where
    carry = [r1 + r2 >= W], so the delta bin of a pair needs only n1 + n2, the carry and the
    tie flags r1 + r2 in {0, W}.
    """
    B = np.asarray(beta, float) * LATTICE_PER_DEG
    W = float(bin_width) * LATTICE_PER_DEG
    if W != np.rint(W) or not np.array_equal(B, np.rint(B)) or np.abs(B).max(initial=0) > 2**52:
        return None
    Bi, Wi = B.astype(np.int64), int(W)
    n = np.floor_divide(Bi, Wi)
    return n, Bi - n * Wi, Wi


class _LatticeAcc:
    """Pair counts by label1 + label2 (label = n + nb in [0, 2 nb]), float64 (2L - 1,).

    tot : all pairs,  ge : pairs with carry (r1 + r2 >= W),  gt : carry without tie
    (r1 + r2 > W),  zero : r1 = r2 = 0 (sum exactly on the lattice, no carry).
    Terms are added with weight +1/-1 (inclusion-exclusion); all values are integers < 2**53.
    """

    def __init__(self, nb):
        self.nb = nb
        self.L = 2 * nb + 1
        self.tot, self.ge, self.gt, self.zero = (np.zeros(2 * self.L - 1) for _ in range(4))

    def delta_counts(self):
        """Exact delta bin counts, float (nb,)."""
        K = self.nb
        size = 4 * K + 2
        floor_cnt = np.zeros(size)  # pairs with floor(s / W) = m, s = beta1 + beta2
        tie_cnt = np.zeros(size)  # pairs with s = m W exactly
        floor_cnt[1:] += self.ge
        floor_cnt[:-1] += self.tot - self.ge
        tie_cnt[1:] += self.ge - self.gt
        tie_cnt[:-1] += self.zero
        m = np.arange(size) - 2 * K
        # interior s in (mW, (m+1)W): delta = |s| folded to [0, 90]
        b_int = np.where(m >= K, 2 * K - m - 1, np.where(m >= 0, m, np.where(m >= -K, -m - 1, 2 * K + m)))
        am = np.abs(m)
        b_tie = np.where(am <= K, np.minimum(am, K - 1), 2 * K - am)
        interior = floor_cnt - tie_cnt
        bad = (b_int < 0) | (b_int >= K)
        if np.any(interior[bad] != 0) or np.any(tie_cnt[(b_tie < 0) | (b_tie >= K)] != 0):
            raise AssertionError("beta1 + beta2 outside (-180, 180]: beta not normalised")
        return np.bincount(np.clip(b_int, 0, K - 1), interior, K) + np.bincount(np.clip(b_tie, 0, K - 1), tie_cnt, K)


#: pairs expanded per vectorised block when pairs are listed one by one (cache-sized)
BAND_CHUNK = 1 << 16
#: approximate costs (ns) on the 2-core benchmark machine that choose between the exact
#: prefix-count strategies (see :func:`_prefix_label_counts`): per (query, label) table entry,
#: per multiply-add of the block product, per listed pair
ROW_COST_NS, PRODUCT_COST_NS, PAIR_COST_NS = 4.0, 0.3, 8.0
#: range of the number Q of remainder buckets of the RIV corner term (powers of two)
MIN_BUCKETS, MAX_BUCKETS = 4, 32768
#: largest (prefix, bucket, label) table of the RIV corner term, in entries
MAX_PREFIX_TABLE = 1 << 22


def _shifted_sum(labels, rows, n_out):
    """Sum over k of rows[k] shifted by labels[k]: float (n_out,).

    labels : int64 (n,);  rows : (n, L) counts by partner label, so that entry (k, a) adds to
    label sum labels[k] + a.
    """
    L = rows.shape[1]
    return np.bincount((labels[:, None] + np.arange(L)).ravel(), rows.ravel(), n_out)


def _range_label_counts(a_own, lo, length, a_items, n_out):
    """Label-sum counts of the listed pairs (k, j), j in [lo[k], lo[k] + length[k]).

    a_own             : labels of the owners k, int64 (n,)
    lo, length        : int64 (n,), a contiguous range of the item arrays per owner
    a_items           : labels of the items, int64 (n_items,)
    Returns float (n_out,).  Pairs are expanded in blocks of about :data:`BAND_CHUNK`.
    """
    out = np.zeros(n_out)
    keep = length > 0
    if not keep.any():
        return out
    a_own, lo, length = a_own[keep], lo[keep], length[keep]
    ends = np.cumsum(length)
    offset = lo - (ends - length)  # item index = pair index + offset of its owner
    first = 0
    while first < a_own.size:
        last = max(int(np.searchsorted(ends, ends[first] - length[first] + BAND_CHUNK, "right")), first + 1)
        ln = length[first:last]
        p0 = int(ends[first] - length[first])
        j = np.arange(p0, int(ends[last - 1])) + np.repeat(offset[first:last], ln)
        out += np.bincount(np.repeat(a_own[first:last], ln) + a_items[j], minlength=n_out)
        first = last
    return out


def _range_carry_counts(a_own, r_own, lo, length, a_items, r_items, W, n_out):
    """Like :func:`_range_label_counts`, but only pairs with a carry: returns (ge, gt), the
    label-sum counts of the listed pairs with r_own + r_item >= W and > W (float (n_out,))."""
    ge, gt = np.zeros(n_out), np.zeros(n_out)
    keep = length > 0
    if not keep.any():
        return ge, gt
    a_own, r_own, lo, length = a_own[keep], r_own[keep], lo[keep], length[keep]
    ends = np.cumsum(length)
    offset = lo - (ends - length)
    first = 0
    while first < a_own.size:
        last = max(int(np.searchsorted(ends, ends[first] - length[first] + BAND_CHUNK, "right")), first + 1)
        ln = length[first:last]
        p0 = int(ends[first] - length[first])
        j = np.arange(p0, int(ends[last - 1])) + np.repeat(offset[first:last], ln)
        ssum = np.repeat(r_own[first:last], ln) + r_items[j]
        lab = np.repeat(a_own[first:last], ln) + a_items[j]
        ge += np.bincount(lab[ssum >= W], minlength=n_out)
        gt += np.bincount(lab[ssum > W], minlength=n_out)
        first = last
    return ge, gt


def _prefix_label_counts(a_query, m, a_items, L, strategy=None):
    """Exact label-sum counts of the pairs (k, j) with j < m[k]:  sum_k  e_{a_query[k]} (*)
    hist(a_items[:m[k]]),  float (2L - 1,).

    a_query : labels of the queries, int64 (nq,) in [0, L)
    m       : prefix lengths, int64 (nq,) in [0, n]
    a_items : labels of the items in their given order, int64 (n,) in [0, L)
    strategy: None (cheapest by the cost model), "rows", "swap" or "blocks" (tests)

    * rows   -- one prefix label histogram per query, (nq, L) table entries;
    * swap   -- the same from the items' side, (n, L) entries: item j pairs with the queries
                whose prefix is longer than j, a prefix of the queries ordered by m descending;
    * blocks -- item prefixes at multiples of a block length b: one (L, L) product summed over
                the n / b blocks, plus the < b pairs per query inside its last block, listed.
    """
    nq, n = a_query.size, a_items.size
    n_out = 2 * L - 1
    if nq == 0 or n == 0:
        return np.zeros(n_out)
    b = int(np.clip(np.sqrt(2.0 * L * L * n * PRODUCT_COST_NS / (nq * PAIR_COST_NS)), 1, n))
    if strategy is None:
        cost_rows = min(nq, n) * L * ROW_COST_NS
        cost_blocks = L * L * (n / b + 1) * PRODUCT_COST_NS + nq * 0.5 * b * PAIR_COST_NS
        strategy = "blocks" if cost_blocks < cost_rows else ("rows" if nq <= n else "swap")
    if strategy == "swap":
        order = np.argsort(-m, kind="stable")
        longer = nq - np.cumsum(np.bincount(m, minlength=n + 1))[:n]  # #(m > j), j < n
        return _prefix_rows(a_items, longer, a_query[order], L)
    if strategy == "rows":
        return _prefix_rows(a_query, m, a_items, L)
    if strategy == "blocks":
        return _prefix_blocks(a_query, m, a_items, L, b)
    raise ValueError(f"unknown strategy {strategy!r}")


#: queries per table of :func:`_prefix_rows` (table of ROW_CHUNK x L entries)
ROW_CHUNK = 4096


def _prefix_rows(a_query, m, a_items, L):
    """Strategy "rows" of :func:`_prefix_label_counts` (same arguments and result).

    Queries are sorted by m and handled ROW_CHUNK at a time: a query's prefix is the running
    histogram up to the chunk's shortest prefix plus a row of the chunk's cumulative table over
    the items up to its longest prefix, so the items are read once in all.
    """
    n_out = 2 * L - 1
    out = np.zeros(n_out)
    order = np.argsort(m, kind="stable")
    ms, aq = m[order], a_query[order]
    base = np.zeros(L)
    done = 0  # base = hist(a_items[:done])
    for c0 in range(0, ms.size, ROW_CHUNK):
        mc, ac = ms[c0 : c0 + ROW_CHUNK], aq[c0 : c0 + ROW_CHUNK]
        lo, hi = int(mc[0]), int(mc[-1])
        base += np.bincount(a_items[done:lo], minlength=L)
        done = lo
        out += np.convolve(np.bincount(ac, minlength=L).astype(float), base)
        if hi > lo:
            # item lo + i lies in the prefix of the chunk's query q iff seg_i = #(mc <= lo + i) <= q
            seg = np.cumsum(np.bincount(mc - lo, minlength=hi - lo + 1))[: hi - lo]
            table = np.bincount(seg * L + a_items[lo:hi], minlength=(mc.size + 1) * L)
            table = np.cumsum(table.reshape(mc.size + 1, L)[: mc.size], axis=0)
            out += _shifted_sum(ac, table.astype(float), n_out)
    return out


def _prefix_blocks(a_query, m, a_items, L, b):
    """Strategy "blocks" of :func:`_prefix_label_counts` with block length b (see there)."""
    n_out = 2 * L - 1
    n = a_items.size
    nblk = n // b + 1
    # prefix histograms at the block boundaries k b, k = 0 .. n // b
    hb = np.bincount((np.arange(n) // b) * L + a_items, minlength=nblk * L).reshape(nblk, L)
    pb = np.zeros((nblk, L))
    np.cumsum(hb[:-1], axis=0, out=pb[1:])
    kq = m // b
    hq = np.bincount(kq * L + a_query, minlength=nblk * L).reshape(nblk, L).astype(float)
    used = np.flatnonzero(hq.any(1) & pb.any(1))
    # exact: integer-valued float64 products and sums stay far below 2**53; einsum keeps this
    # single-threaded (no BLAS)
    mat = np.einsum("ka,kb->ab", hq[used], pb[used], optimize=False)
    out = np.bincount((np.arange(L)[:, None] + np.arange(L)).ravel(), mat.ravel(), n_out)
    return out + _range_label_counts(a_query, kq * b, m - kq * b, a_items, n_out)


def _lattice_term(acc, w, rG, aG, rS, aS, W):
    """Add w x (pair counts of P1 group G against P2 set S) to acc.

    rG, aG : remainder r and label of the P1 group, int64 (nG,)
    rS, aS : remainder r (ascending) and label of S, int64 (nS,)
    The carry partners of a P1 with remainder r1 are the S with r2 >= W - r1, a suffix
    S[p:] of the r-sorted S (p by binary search; the strict r2 > W - r1 starts at p' >= p).  So
    #(carry) = #(all) - #(pairs with S[:p]) is an exact prefix count
    (:func:`_prefix_label_counts`), and the ties S[p:p'] are listed.
    """
    nS, nG, L = rS.size, rG.size, acc.L
    if nS == 0 or nG == 0:
        return
    n_out = 2 * L - 1
    tot = np.convolve(np.bincount(aG, minlength=L).astype(float), np.bincount(aS, minlength=L).astype(float))
    acc.tot += w * tot
    nzS = int(np.searchsorted(rS, 0, side="right"))  # rS sorted: r = 0 first
    if nzS and np.any(rG == 0):
        acc.zero += w * np.convolve(
            np.bincount(aG[rG == 0], minlength=L).astype(float), np.bincount(aS[:nzS], minlength=L).astype(float)
        )
    threshold = W - rG
    p_ge = np.searchsorted(rS, threshold, side="left")
    p_gt = np.searchsorted(rS, threshold, side="right")
    no_carry = _prefix_label_counts(aG, p_ge, aS, L)
    ties = _range_label_counts(aG, p_ge, p_gt - p_ge, aS, n_out)
    acc.ge += w * (tot - no_carry)
    acc.gt += w * (tot - no_carry - ties)


def _lattice_prefix_term(acc, r1, a1, m1, r2, a2, W):
    """Add the pair counts of each P1 k against the prefix S[:m1[k]] of a P2 sequence S.

    r1, a1, m1 : remainder, label and prefix length of the P1, int64 (n1,)
    r2, a2     : remainder and label of S in its given order, int64 (n2,)
    Used for the RIV corner D = {bi < ci, bj > cj}: with S = {bi < ci} ordered by bj
    descending, D of every P1 of the group is a prefix.  The remainders are cut into Q buckets
    u = floor(Q r / W).  A P1 with threshold t = W - r1 has a certain carry, without tie, with
    every partner of bucket u > floor(Q t / W), and none with those of lower buckets, so these
    are counted from one (prefix, bucket, label) table; the partners of bucket floor(Q t / W)
    in the prefix (a contiguous range once S is stably ordered by bucket) are listed and
    compared exactly.
    """
    n1, n2, L = r1.size, r2.size, acc.L
    if n1 == 0 or n2 == 0:
        return
    pairs = float(m1.sum())
    if pairs == 0:
        return
    n_out = 2 * L - 1
    q_max = max(MAX_PREFIX_TABLE // ((n1 + 1) * L), 1)
    Q = int(
        np.clip(
            2 ** np.round(np.log2(max(np.sqrt(2.0 * pairs / ((n1 + 1) * L)), 1.0))),
            MIN_BUCKETS,
            max(min(MAX_BUCKETS, q_max), MIN_BUCKETS),
        )
    )
    u2 = (r2 * Q) // W
    band = ((W - r1) * Q) // W  # in [0, Q]
    k1 = np.empty(n1, np.int64)
    ms = np.sort(m1)
    k1[np.argsort(m1, kind="stable")] = np.arange(n1)
    seg = np.cumsum(np.bincount(ms, minlength=n2 + 1))[:n2]  # S[p] in prefix k iff k >= seg
    T = np.bincount((seg * Q + u2) * L + a2, minlength=(n1 + 1) * Q * L).reshape(n1 + 1, Q, L)
    np.cumsum(T, axis=0, out=T)  # T[k, u] = prefix of length ms[k], bucket u
    T = T[k1]  # the prefix of every P1, (n1, Q, L)
    rows = np.arange(n1)
    in_band = band < Q
    vb = np.minimum(band, Q - 1)
    length = np.where(in_band, T[rows, vb].sum(1), 0)  # prefix partners in bucket band
    np.cumsum(T, axis=1, out=T)  # T[k, v] = buckets <= v
    total = T[:, -1]
    acc.tot += _shifted_sum(a1, total, n_out)
    certain = _shifted_sum(a1, total - T[rows, vb], n_out)  # buckets > band
    del T
    z1, z2 = r1 == 0, r2 == 0
    if z1.any() and z2.any():
        Z = np.bincount(seg[z2] * L + a2[z2], minlength=(n1 + 1) * L).reshape(n1 + 1, L)
        Z = np.cumsum(Z, axis=0)
        acc.zero += _shifted_sum(a1[z1], Z[k1[z1]].astype(float), n_out)
    o = np.argsort(u2.astype(np.uint16), kind="stable")  # by bucket, then position in S
    block = np.searchsorted(u2[o], np.arange(Q))
    lo = block[vb]
    ge, gt = _range_carry_counts(a1, r1, lo, length, a2[o], r2[o], W, n_out)
    acc.ge += certain + ge
    acc.gt += certain + gt


def _lattice_terms(acc, lat, r_order, ci, cj, bi, bj, nJ):
    """The 'all', A(ci) and B(cj) terms of :func:`_delta_counts_sorted` on the lattice."""
    n, r, W = lat
    a = n + acc.nb
    full_i, full_j = ci == 0, cj == nJ - 1
    r_s, a_s, bi_s, bj_s = r[r_order], a[r_order], bi[r_order], bj[r_order]
    by_label = np.argsort(a, kind="stable")

    def groups(key, mask):
        idx = by_label[mask[by_label]]
        o = np.argsort(key[idx], kind="stable")  # by key, then label
        idx = idx[o]
        cuts = np.flatnonzero(np.diff(key[idx])) + 1
        return [(int(key[g[0]]), g) for g in np.split(idx, cuts) if g.size]

    for sgn, mask in ((1, full_i & full_j), (-1, ~full_i & ~full_j)):
        p1 = by_label[mask[by_label]]
        _lattice_term(acc, sgn, r[p1], a[p1], r_s, a_s, W)
    # A(ci) = {bi >= ci} for P1 with a theta2' bound, B(cj) = {bj <= cj} for a theta3' bound
    for c, p1 in groups(ci, ~full_i):
        sel = bi_s >= c
        _lattice_term(acc, 1, r[p1], a[p1], r_s[sel], a_s[sel], W)
    for c, p1 in groups(cj, ~full_j):
        sel = bj_s <= c
        _lattice_term(acc, 1, r[p1], a[p1], r_s[sel], a_s[sel], W)
    # D(ci, cj) = {bi < ci, bj > cj} for RIV: {bi < ci} ordered by bj descending, D a prefix
    by_bj = np.argsort(-bj, kind="stable")
    bi_d, bj_d, r_d, a_d = bi[by_bj], bj[by_bj], r[by_bj], a[by_bj]
    for c, p1 in groups(ci, ~full_i & ~full_j):
        sel = bi_d < c
        neg_bj = -bj_d[sel]
        m1 = np.searchsorted(neg_bj, -cj[p1], side="left")  # #(bj > cj)
        _lattice_prefix_term(acc, r[p1], a[p1], m1, r_d[sel], a_d[sel], W)


def _cic(row, k_lo, k_hi, frac, n_rows, M):
    """Cloud-in-cell histogram, shape (n_rows, M): weight 1-frac at k_lo, frac at k_hi."""
    w = np.bincount(row * M + k_lo, weights=1.0 - frac, minlength=n_rows * M)
    w += np.bincount(row * M + k_hi, weights=frac, minlength=n_rows * M)
    return w.reshape(n_rows, M)


def uniform_beta_samples(n: int = 3600) -> PairSamples:
    """P1/P2 samples whose beta is uniform on (-90, 90] (n cell-centred values), no region rules.

    Fed through the same pair code this gives the paper's baselines P(delta) = delta/90 and
    P(alpha) = (alpha/90)^2 (Fig. 4(e,f) dotted/dash-dotted curves).
    """
    beta = -90.0 + (np.arange(n) + 0.5) * 180.0 / n
    z = np.zeros(n)
    return PairSamples(z, z, beta, np.zeros(1), region_rules=False)
