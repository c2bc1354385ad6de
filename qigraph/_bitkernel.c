/* The bit-packed boolean product behind qigraph.binary.product.
 *
 * Binary matrices are packed by rows: bit i of row r is bit (i % 64) of 64-bit word
 * i / 64 (numpy.packbits with bitorder="little", padded to whole words).  The kernel
 * computes
 *     out[r] = OR over {i : A[r] has bit i} of B[i]
 * by the method of the Four Russians (M4RM): for each byte of the inner index it
 * tabulates the OR of every subset of the eight rows of B that the byte addresses (256
 * rows, each the OR of two earlier ones), and ORs into out[r] the table row that the byte
 * of A[r] selects.  Everything is bitwise: the result is exact.
 *
 * Cache blocking (as in M4RI).  The output is computed in tiles of `tile_rows` rows by
 * `band` words (a multiple of 8 words: one AVX-512 register, or two AVX2 ones) in a
 * contiguous buffer.  For each 64-bit word of the inner index the eight tables of its
 * bytes are built for the tile's band (8 x 256 x band words, meant to stay in L2), and
 * each row of the tile ORs its eight table rows in registers before a single store, so
 * the tile is read and written once per 64 inner indices instead of once per 8.  The
 * nonzero words of the tile's rows of A are first listed by inner word (row index and
 * word, in row order), so each pass reads them sequentially and zero words cost nothing.
 * An inner byte that no row of the tile uses, or whose eight rows of B are zero in the
 * band, builds no table: causal (block triangular) and sparse operands stay cheap.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__)
#define QIGRAPH_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define QIGRAPH_CLONES
#endif

#define LANE 8 /* words per vector step; bands are whole multiples of it */
#define MAX_TILE_ROWS ((Py_ssize_t)1 << 30) /* row indices within a tile are uint32 */

typedef struct {
    const uint64_t *A, *B;
    uint64_t *out;
    Py_ssize_t rows, inner, wa, wb; /* A: rows x wa words, B: inner x wb, out: rows x wb */
    Py_ssize_t tile_rows, band;
} product_t;

/* Rows 1..255 of the table T (256 rows of `band` words) of the eight rows src[0..7] of B
 * (NULL: zero) between words c0 and c0 + w, padded with zeros; row 0 stays zero. */
QIGRAPH_CLONES
static void build_table(uint64_t *restrict T, const uint64_t *const src[8], Py_ssize_t c0,
                        Py_ssize_t w, Py_ssize_t band) {
    for (int i = 0; i < 8; i++) {
        uint64_t *dst = T + ((Py_ssize_t)1 << i) * band;
        Py_ssize_t copied = src[i] ? w : 0;
        if (copied) memcpy(dst, src[i] + c0, (size_t)copied * sizeof(uint64_t));
        memset(dst + copied, 0, (size_t)(band - copied) * sizeof(uint64_t));
    }
    for (int v = 3; v < 256; v++) {
        if (!(v & (v - 1))) continue;
        const uint64_t *restrict hi = T + (Py_ssize_t)(v & (v - 1)) * band;
        const uint64_t *restrict lo = T + (Py_ssize_t)(v & -v) * band;
        uint64_t *restrict dst = T + (Py_ssize_t)v * band;
        for (Py_ssize_t u = 0; u < band; u += LANE)
            for (int i = 0; i < LANE; i++) dst[u + i] = hi[u + i] | lo[u + i];
    }
}

/* tile[row[e]] |= the rows of the eight tables T + k * 256 * band that the bytes k of
 * word[e] & used select, for e < count.  Without branches: a byte outside `used` selects
 * row 0, which is zero. */
QIGRAPH_CLONES
static void gather(uint64_t *restrict tile, const uint32_t *row, const uint64_t *word,
                   Py_ssize_t count, uint64_t used, const uint64_t *restrict T,
                   Py_ssize_t band) {
    for (Py_ssize_t e = 0; e < count; e++) {
        const uint64_t a = word[e] & used;
        if (!a) continue;
        const uint64_t *src[8];
        for (int k = 0; k < 8; k++)
            src[k] = T + ((Py_ssize_t)k << 8 | (Py_ssize_t)((a >> (8 * k)) & 0xff)) * band;
        uint64_t *restrict dst = tile + (Py_ssize_t)row[e] * band;
        for (Py_ssize_t u = 0; u < band; u += LANE) {
            uint64_t acc[LANE];
            for (int i = 0; i < LANE; i++) acc[i] = dst[u + i];
            for (int k = 0; k < 8; k++)
                for (int i = 0; i < LANE; i++) acc[i] |= src[k][u + i];
            for (int i = 0; i < LANE; i++) dst[u + i] = acc[i];
        }
    }
}

/* Whether any of the rows src[0..7] (NULL: zero) is nonzero in words c0 .. c0 + w - 1. */
static int any_nonzero(const uint64_t *const src[8], Py_ssize_t c0, Py_ssize_t w) {
    for (int i = 0; i < 8; i++) {
        if (!src[i]) continue;
        for (Py_ssize_t c = c0; c < c0 + w; c++)
            if (src[i][c]) return 1;
    }
    return 0;
}

/* The nonzero words of the rows A[0 .. rows-1] (wa words each, bits at or past `inner`
 * dropped), listed by inner word: those of inner word iw are word[start[iw] ..
 * start[iw + 1] - 1], in row order, their rows in row[].  usage[iw] is the OR of them.
 * row and word are grown as needed (capacity in entries).  Returns 0, or -1 when out of
 * memory. */
static int list_words(const uint64_t *A, Py_ssize_t rows, Py_ssize_t inner, Py_ssize_t wa,
                      uint64_t *usage, uint64_t *start, uint32_t **row, uint64_t **word,
                      Py_ssize_t *capacity) {
    const Py_ssize_t words = (inner + 63) / 64;
    const uint64_t last = inner % 64 ? ((uint64_t)1 << (inner % 64)) - 1 : ~(uint64_t)0;
    memset(usage, 0, (size_t)words * sizeof(uint64_t));
    memset(start, 0, (size_t)(words + 1) * sizeof(uint64_t));
    for (Py_ssize_t r = 0; r < rows; r++) {
        for (Py_ssize_t iw = 0; iw < words; iw++) {
            uint64_t a = A[r * wa + iw] & (iw == words - 1 ? last : ~(uint64_t)0);
            usage[iw] |= a;
            start[iw + 1] += a != 0;
        }
    }
    for (Py_ssize_t iw = 0; iw < words; iw++) start[iw + 1] += start[iw];
    if ((Py_ssize_t)start[words] > *capacity) {
        free(*row);
        free(*word);
        *capacity = (Py_ssize_t)start[words];
        *row = malloc((size_t)*capacity * sizeof(uint32_t));
        *word = malloc((size_t)*capacity * sizeof(uint64_t));
        if (!*row || !*word) return -1;
    }
    uint32_t *rw = *row;
    uint64_t *wd = *word;
    for (Py_ssize_t i0 = 0; i0 < words; i0 += 8) { /* a cache line of each row at a time */
        const Py_ssize_t i1 = i0 + 8 < words ? i0 + 8 : words;
        for (Py_ssize_t r = 0; r < rows; r++) {
            for (Py_ssize_t iw = i0; iw < i1; iw++) {
                uint64_t a = A[r * wa + iw] & (iw == words - 1 ? last : ~(uint64_t)0);
                if (!a) continue;
                rw[start[iw]] = (uint32_t)r;
                wd[start[iw]++] = a;
            }
        }
    }
    for (Py_ssize_t iw = words; iw > 0; iw--) start[iw] = start[iw - 1];
    start[0] = 0;
    return 0;
}

/* The words of the buffer `work` of m4rm: the tile, the tables, usage and start. */
static size_t work_words(const product_t *p) {
    const Py_ssize_t words = (p->inner + 63) / 64;
    return (size_t)(p->tile_rows * p->band + 8 * 256 * p->band + 2 * words + 1);
}

/* out = A B.  `work` holds work_words(p) words, row 0 of each table zero.  Returns 0, or -1 when out of memory. */
static int m4rm(const product_t *p, uint64_t *work) {
    const Py_ssize_t words = (p->inner + 63) / 64, band = p->band, wb = p->wb, wa = p->wa;
    uint64_t *tile = work, *tables = tile + p->tile_rows * band, *usage = tables + 8 * 256 * band,
             *start = usage + words;
    uint32_t *row = NULL;
    uint64_t *word = NULL;
    Py_ssize_t capacity = 0;
    int status = 0;
    for (Py_ssize_t r0 = 0; r0 < p->rows && !status; r0 += p->tile_rows) {
        const Py_ssize_t rows = p->rows - r0 < p->tile_rows ? p->rows - r0 : p->tile_rows;
        const uint64_t *A = p->A + r0 * wa;
        status = list_words(A, rows, p->inner, wa, usage, start, &row, &word, &capacity);
        for (Py_ssize_t c0 = 0; c0 < wb && !status; c0 += band) {
            const Py_ssize_t w = wb - c0 < band ? wb - c0 : band;
            memset(tile, 0, (size_t)(rows * band) * sizeof(uint64_t));
            for (Py_ssize_t iw = 0; iw < words; iw++) {
                if (!usage[iw]) continue;
                uint64_t used = 0;
                for (int k = 0; k < 8; k++) {
                    if (!((usage[iw] >> (8 * k)) & 0xff)) continue;
                    const uint64_t *src[8];
                    for (int i = 0; i < 8; i++) {
                        Py_ssize_t b = 64 * iw + 8 * k + i;
                        src[i] = b < p->inner ? p->B + b * wb : NULL;
                    }
                    if (!any_nonzero(src, c0, w)) continue;
                    build_table(tables + (Py_ssize_t)k * 256 * band, src, c0, w, band);
                    used |= (uint64_t)0xff << (8 * k);
                }
                if (used)
                    gather(tile, row + start[iw], word + start[iw],
                           (Py_ssize_t)(start[iw + 1] - start[iw]), used, tables, band);
            }
            uint64_t *out = p->out + r0 * wb + c0;
            for (Py_ssize_t r = 0; r < rows; r++)
                memcpy(out + r * wb, tile + r * band, (size_t)w * sizeof(uint64_t));
        }
    }
    free(row);
    free(word);
    return status;
}

static int need(Py_buffer *buf, Py_ssize_t words, const char *name) {
    if (buf->len < words * (Py_ssize_t)sizeof(uint64_t)) {
        PyErr_Format(PyExc_ValueError, "%s: expected at least %zd bytes, found %zd", name,
                     words * (Py_ssize_t)sizeof(uint64_t), buf->len);
        return 0;
    }
    return 1;
}

PyDoc_STRVAR(or_product_doc,
"or_product(A, B, out, rows, inner, wa, wb, tile_rows, band)\n--\n\n"
"out[r] = OR of B[i] over the bits i < inner of A[r]: all three C-contiguous uint64\n"
"buffers, A rows x wa words, B inner x wb words, out rows x wb words (overwritten).\n"
"Computed in tiles of tile_rows rows by band words (a positive multiple of 8).\n"
"Releases the GIL.");

static PyObject *or_product(PyObject *self, PyObject *args) {
    Py_buffer a, b, out;
    product_t p;
    if (!PyArg_ParseTuple(args, "y*y*w*nnnnnn", &a, &b, &out, &p.rows, &p.inner, &p.wa, &p.wb,
                          &p.tile_rows, &p.band))
        return NULL;
    PyObject *result = NULL;
    if (p.rows < 0 || p.inner < 0 || p.wa < (p.inner + 63) / 64 || p.wb < 0) {
        PyErr_SetString(PyExc_ValueError, "or_product: inconsistent sizes");
        goto done;
    }
    if (p.tile_rows < 1 || p.band < LANE || p.band % LANE) {
        PyErr_Format(PyExc_ValueError,
                     "or_product: expected tile_rows >= 1 and band a positive multiple of %d, "
                     "found %zd and %zd", LANE, p.tile_rows, p.band);
        goto done;
    }
    if (!need(&a, p.rows * p.wa, "A") || !need(&b, p.inner * p.wb, "B") ||
        !need(&out, p.rows * p.wb, "out"))
        goto done;
    p.A = (const uint64_t *)a.buf;
    p.B = (const uint64_t *)b.buf;
    p.out = (uint64_t *)out.buf;
    if (p.rows && p.wb) {
        if (p.tile_rows > p.rows) p.tile_rows = p.rows;
        if (p.tile_rows > MAX_TILE_ROWS) p.tile_rows = MAX_TILE_ROWS;
        if (p.band > p.wb) p.band = (p.wb + LANE - 1) / LANE * LANE;
        size_t bytes = (work_words(&p) * sizeof(uint64_t) + 63) / 64 * 64;
        uint64_t *work = aligned_alloc(64, bytes); /* whole tile rows are whole cache lines */
        if (!work) {
            PyErr_NoMemory();
            goto done;
        }
        for (int k = 0; k < 8; k++) /* row 0 of each table */
            memset(work + p.tile_rows * p.band + (Py_ssize_t)k * 256 * p.band, 0,
                   (size_t)p.band * sizeof(uint64_t));
        int status;
        Py_BEGIN_ALLOW_THREADS
        status = m4rm(&p, work);
        Py_END_ALLOW_THREADS
        free(work);
        if (status) {
            PyErr_NoMemory();
            goto done;
        }
    }
    result = Py_None;
    Py_INCREF(result);
done:
    PyBuffer_Release(&a);
    PyBuffer_Release(&b);
    PyBuffer_Release(&out);
    return result;
}

static PyMethodDef methods[] = {
    {"or_product", or_product, METH_VARARGS, or_product_doc},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_bitkernel",
    "Bit-packed boolean matrix product (method of the Four Russians, cache-blocked).", -1,
    methods,
};

PyMODINIT_FUNC PyInit__bitkernel(void) { return PyModule_Create(&module); }
