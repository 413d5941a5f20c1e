/* See hull_refit.h (each kernel's NumPy reference is named there). */
#include "hull_refit.h"

#include "symmetric6.h"
#include "view.h"

#include <math.h>
#include <string.h>

/* ---- null directions: shifted Cholesky, two inverse-iteration steps ------------------- */

/* The reference sums with np.einsum: a product of two contiguous runs (length < 8) as the sum of
 * its even terms plus the sum of its odd ones (two lanes), any other run in order. The same
 * order here gives the same last digits, which the pushed hull's refits of near-parallel facets
 * depend on (a different order moved a facet of two soles at k 16 by 5e-7). */
/* The groups are refitted LANES at a time, each operation across the block in an inner
 * loop: one group's factor and solves are a chain of dependent divisions and square roots; a
 * block keeps several in flight (and vectorises). Each group's operations are its own, in the
 * reference's order. */
#define LANES 4

void sa_null_directions(ptrdiff_t m, int d, const double *guess, const double *gram, double *x,
                        double *pivots)
{
    enum { D = SA_REFIT_MAXD, B = LANES };
    const int dd = d * d;
    for (ptrdiff_t g0 = 0; g0 < m; g0 += B) {
        const int nb = m - g0 < B ? (int)(m - g0) : B;
        double A[D][D][B], L[D][D][B], y[D][B], v[D][B], trace[B], shift[B];
        for (int b = 0; b < B; b++) { /* a short block repeats its first group */
            const double *Ag = gram + (g0 + (b < nb ? b : 0)) * dd;
            const double *vg = guess + (g0 + (b < nb ? b : 0)) * d;
            for (int i = 0; i < d; i++) {
                for (int j = 0; j <= i; j++) {
                    A[i][j][b] = Ag[i * d + j];
                }
                v[i][b] = vg[i];
            }
        }
        for (int b = 0; b < B; b++) {
            trace[b] = 0.0;
        }
        for (int i = 0; i < d; i++) {
            for (int b = 0; b < B; b++) {
                trace[b] += A[i][i][b];
            }
        }
        for (int b = 0; b < B; b++) {
            shift[b] = 1e-13 * trace[b];
        }
        for (int j = 0; j < d; j++) {
            /* L[i][j] for i >= j: (A[i][j] - <L[i][:j], L[j][:j]>) in two lanes, as einsum */
            for (int i = j; i < d; i++) {
                double even[B] = {0.0}, odd[B] = {0.0}, t[B];
                for (int k = 0; k + 1 < j; k += 2) {
                    for (int b = 0; b < B; b++) {
                        even[b] += L[i][k][b] * L[j][k][b];
                        odd[b] += L[i][k + 1][b] * L[j][k + 1][b];
                    }
                }
                if (j % 2) {
                    for (int b = 0; b < B; b++) {
                        even[b] += L[i][j - 1][b] * L[j][j - 1][b];
                    }
                }
                for (int b = 0; b < B; b++) {
                    t[b] = even[b] + odd[b];
                }
                if (i == j) {
                    for (int b = 0; b < B; b++) {
                        const double diag = (A[j][j][b] + shift[b]) - t[b];
                        L[j][j][b] = sqrt(diag > 1e-300 ? diag : 1e-300);
                    }
                } else {
                    for (int b = 0; b < B; b++) {
                        L[i][j][b] = (A[i][j][b] - t[b]) / L[j][j][b];
                    }
                }
            }
        }
        for (int step = 0; step < 2; step++) {
            for (int i = 0; i < d; i++) {
                double even[B] = {0.0}, odd[B] = {0.0};
                for (int k = 0; k + 1 < i; k += 2) {
                    for (int b = 0; b < B; b++) {
                        even[b] += L[i][k][b] * y[k][b];
                        odd[b] += L[i][k + 1][b] * y[k + 1][b];
                    }
                }
                if (i % 2) {
                    for (int b = 0; b < B; b++) {
                        even[b] += L[i][i - 1][b] * y[i - 1][b];
                    }
                }
                for (int b = 0; b < B; b++) {
                    y[i][b] = (v[i][b] - (even[b] + odd[b])) / L[i][i][b];
                }
            }
            for (int i = d - 1; i >= 0; i--) {
                double t[B] = {0.0}; /* a strided run in the reference: in order */
                for (int k = i + 1; k < d; k++) {
                    for (int b = 0; b < B; b++) {
                        t[b] += L[k][i][b] * v[k][b];
                    }
                }
                for (int b = 0; b < B; b++) {
                    v[i][b] = (y[i][b] - t[b]) / L[i][i][b];
                }
            }
            double norm[B] = {0.0};
            for (int i = 0; i < d; i++) {
                for (int b = 0; b < B; b++) {
                    norm[b] += v[i][b] * v[i][b];
                }
            }
            for (int b = 0; b < B; b++) {
                norm[b] = sqrt(norm[b]);
            }
            for (int i = 0; i < d; i++) {
                for (int b = 0; b < B; b++) {
                    v[i][b] /= norm[b];
                }
            }
        }
        for (int b = 0; b < nb; b++) {
            const double tr = trace[b] > 1e-300 ? trace[b] : 1e-300;
            for (int i = 0; i < d; i++) {
                x[(g0 + b) * d + i] = v[i][b];
                pivots[(g0 + b) * d + i] = L[i][i][b] * L[i][i][b] / tr;
            }
        }
    }
}

/* ---- rank 5 of a face: Gram matrix, then symmetric6.c's Sturm counts ------------------- */

/* The band about the threshold (relative) where the decision is left to the reference: the
 * eigenvalues here and eigvalsh's differ by a few roundoffs of the largest, ~1e-15 of it, far
 * inside 1e-3 of a 1e-9 threshold. */
#define UNDECIDED_BAND 1e-3

void sa_face_rank(ptrdiff_t m, int ngroups, const int *sizes, const int *loaded,
                  const double *G, const double *V, double tol, double rel, signed char *keep)
{
    enum { D = SA_RANK_DIM };
    ptrdiff_t total = 0;
    for (int s = 0; s < ngroups; s++) {
        total += sizes[s];
    }
    for (ptrdiff_t r = 0; r < m; r++) {
        double z[D][D] = {{0.0}};
        const double *Gs = G, *vals = V + r * total;
        int finite = 1;
        for (int s = 0; s < ngroups; Gs += (ptrdiff_t)sizes[s] * D, vals += sizes[s], s++) {
            const int k = sizes[s];
            double top = -INFINITY;
            int best = 0;
            for (int j = 0; j < k; j++) {
                finite &= isfinite(vals[j]) != 0;
                if (vals[j] > top) { /* the first maximiser, as np.argmax */
                    top = vals[j];
                    best = j;
                }
            }
            const double bar = top - tol;
            const int cone = top >= -tol;
            double S[D] = {0.0}, count = 0.0;
            for (int j = 0; j < k; j++) {
                const double *g = Gs + j * D;
                const int mask = vals[j] >= bar;
                const double w = (double)(cone && mask) + (loaded[s] ? (double)mask : 0.0);
                if (loaded[s] && mask) {
                    count += 1.0;
                    for (int i = 0; i < D; i++) {
                        S[i] += g[i];
                    }
                }
                if (w != 0.0) {
                    for (int i = 0; i < D; i++) {
                        for (int c = 0; c <= i; c++) {
                            z[i][c] += w * (g[i] * g[c]);
                        }
                    }
                }
            }
            if (loaded[s]) {
                const double *b = Gs + best * D;
                for (int i = 0; i < D; i++) {
                    for (int c = 0; c <= i; c++) {
                        z[i][c] += count * (b[i] * b[c]) - (S[i] * b[c] + S[c] * b[i]);
                    }
                }
            }
        }
        keep[r] = finite ? (signed char)sa_second_above6(z, rel, UNDECIDED_BAND) : (signed char)-1;
    }
}

/* ---- distinct rows: an open-addressing hash table of row indices ------------------------- */

size_t sa_first_rows_table(ptrdiff_t m)
{
    size_t size = 16;
    while (size < 2 * (size_t)m) {
        size *= 2;
    }
    return size;
}

ptrdiff_t sa_first_rows(ptrdiff_t m, int k, const double *R, int64_t *table, int64_t *first)
{
    const size_t size = sa_first_rows_table(m), mask = size - 1;
    for (size_t t = 0; t < size; t++) {
        table[t] = -1;
    }
    ptrdiff_t count = 0;
    for (ptrdiff_t i = 0; i < m; i++) {
        const double *row = R + i * k;
        uint64_t h = 0x9E3779B97F4A7C15ULL;
        for (int c = 0; c < k; c++) {
            uint64_t bits;
            memcpy(&bits, row + c, sizeof bits);
            h = (h ^ bits) * 0xFF51AFD7ED558CCDULL;
            h ^= h >> 32;
        }
        size_t t = (size_t)h & mask;
        for (;;) {
            const int64_t j = table[t];
            if (j < 0) {
                table[t] = i;
                first[count++] = i;
                break;
            }
            if (memcmp(R + j * k, row, sizeof(double) * (size_t)k) == 0) {
                break;
            }
            t = (t + 1) & mask;
        }
    }
    return count; /* first-seen order: ascending already */
}

/* ---- closure of a triangulated hull: ridge parity in a hash table ------------------------ */

/* MurmurHash3's finaliser: every bit of the key reaches the low bits (a ridge's bits may all be
 * high ones). */
static size_t ridge_home(uint64_t key, size_t mask)
{
    key ^= key >> 33;
    key *= 0xFF51AFD7ED558CCDULL;
    key ^= key >> 33;
    key *= 0xC4CEB9FE1A85EC53ULL;
    key ^= key >> 33;
    return (size_t)key & mask;
}

int sa_ridges_paired(ptrdiff_t m, int d, const int32_t *simplices, uint64_t *table)
{
    /* each slot: a ridge's bit set, or 0 (empty: a ridge of d - 1 >= 1 vertices is never 0);
     * a ridge seen an odd number of times so far is stored, an even one removed by backward
     * shift deletion, so the hull is closed when the table ends empty */
    const size_t size = sa_first_rows_table(m * d), mask = size - 1;
    memset(table, 0, sizeof(uint64_t) * size);
    ptrdiff_t stored = 0;
    int zero_odd = 0; /* the empty ridge (d = 1), counted apart from the table's */
    for (ptrdiff_t f = 0; f < m; f++) {
        const int32_t *v = simplices + f * d;
        uint64_t full = 0;
        for (int c = 0; c < d; c++) {
            if (v[c] < 0 || v[c] > 63) {
                return -1;
            }
            full |= (uint64_t)1 << v[c];
        }
        for (int c = 0; c < d; c++) {
            const uint64_t key = full ^ ((uint64_t)1 << v[c]);
            if (key == 0) {
                zero_odd ^= 1;
                continue;
            }
            size_t t = ridge_home(key, mask);
            while (table[t] != 0 && table[t] != key) {
                t = (t + 1) & mask;
            }
            if (table[t] == 0) {
                table[t] = key;
                stored++;
                continue;
            }
            /* remove it: shift later entries of its run back where their home allows */
            size_t hole = t;
            for (size_t j = (hole + 1) & mask; table[j] != 0; j = (j + 1) & mask) {
                const size_t home = ridge_home(table[j], mask);
                /* j's entry may move to the hole when home is not cyclically in (hole, j] */
                const int between = hole <= j ? (home > hole && home <= j)
                                              : (home > hole || home <= j);
                if (!between) {
                    table[hole] = table[j];
                    hole = j;
                }
            }
            table[hole] = 0;
            stored--;
        }
    }
    return stored == 0 && !zero_odd;
}

/* ---- row maxima of a product ------------------------------------------------------------- */

void sa_row_max(ptrdiff_t m, ptrdiff_t n, int k, const double *A, const double *B, double *BT,
                double *out)
{
    enum { CHUNK = 64 };
    for (ptrdiff_t j = 0; j < n; j++) {
        for (int c = 0; c < k; c++) {
            BT[c * n + j] = B[j * k + c];
        }
    }
    for (ptrdiff_t i = 0; i < m; i++) {
        const double *a = A + i * k;
        double best = -INFINITY;
        for (ptrdiff_t j0 = 0; j0 < n; j0 += CHUNK) {
            const ptrdiff_t len = n - j0 < CHUNK ? n - j0 : CHUNK;
            double acc[CHUNK];
            for (ptrdiff_t j = 0; j < len; j++) {
                acc[j] = a[0] * BT[j0 + j];
            }
            for (int c = 1; c < k; c++) {
                const double ac = a[c], *col = BT + c * n + j0;
                for (ptrdiff_t j = 0; j < len; j++) {
                    acc[j] += ac * col[j];
                }
            }
            for (ptrdiff_t j = 0; j < len; j++) {
                best = acc[j] > best ? acc[j] : best;
            }
        }
        out[i] = best;
    }
}
