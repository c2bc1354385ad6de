/* The bit-packed boolean product behind qigraph.binary.product.
 *
 * Binary matrices are packed by rows: bit i of row r is bit (i % 64) of 64-bit word
 * i / 64 (numpy.packbits with bitorder="little", padded to whole words).  For
 *     out[r] |= OR over {i : A[r] has bit i} of B[i]
 * the method of the Four Russians (M4RM) groups the inner index by bytes: for each
 * byte position t it tabulates the OR of every subset of the eight rows B[8t..8t+7]
 * (256 rows, each built from an earlier one with a single OR), then ORs into out[r] the
 * table row that the byte t of A[r] selects.  Zero bytes cost nothing, so causal
 * (block triangular) and sparse operands are cheap.  Everything is bitwise: the result
 * is exact.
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

QIGRAPH_CLONES
static void or_rows(uint64_t *restrict dst, const uint64_t *restrict a,
                    const uint64_t *restrict b, Py_ssize_t words) {
    for (Py_ssize_t w = 0; w < words; w++) dst[w] = a[w] | b[w];
}

QIGRAPH_CLONES
static void or_into(uint64_t *restrict dst, const uint64_t *restrict src, Py_ssize_t words) {
    for (Py_ssize_t w = 0; w < words; w++) dst[w] |= src[w];
}

static void m4rm(const uint64_t *A, const uint64_t *B, uint64_t *out, Py_ssize_t rows,
                 Py_ssize_t inner, Py_ssize_t wa, Py_ssize_t wb, uint64_t *table) {
    Py_ssize_t chunks = (inner + 7) / 8;
    for (Py_ssize_t t = 0; t < chunks; t++) {
        Py_ssize_t word = t / 8, base = 8 * t;
        int shift = (int)(8 * (t % 8));
        int used = 0;
        for (Py_ssize_t r = 0; r < rows && !used; r++)
            used = ((A[r * wa + word] >> shift) & 0xff) != 0;
        if (!used) continue;
        memset(table, 0, (size_t)wb * sizeof(uint64_t));
        for (int v = 1; v < 256; v++) {
            int low = __builtin_ctz((unsigned)v);
            const uint64_t *prev = table + (Py_ssize_t)(v & (v - 1)) * wb;
            uint64_t *dst = table + (Py_ssize_t)v * wb;
            if (base + low < inner)
                or_rows(dst, prev, B + (base + low) * wb, wb);
            else
                memcpy(dst, prev, (size_t)wb * sizeof(uint64_t));
        }
        for (Py_ssize_t r = 0; r < rows; r++) {
            unsigned v = (unsigned)((A[r * wa + word] >> shift) & 0xff);
            if (v) or_into(out + r * wb, table + (Py_ssize_t)v * wb, wb);
        }
    }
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
"or_product(A, B, out, rows, inner, wa, wb)\n--\n\n"
"out[r] |= OR of B[i] over the bits i of A[r]; all three C-contiguous uint64 buffers,\n"
"A rows x wa words, B inner x wb words, out rows x wb words.  Releases the GIL.");

static PyObject *or_product(PyObject *self, PyObject *args) {
    Py_buffer a, b, out;
    Py_ssize_t rows, inner, wa, wb;
    if (!PyArg_ParseTuple(args, "y*y*w*nnnn", &a, &b, &out, &rows, &inner, &wa, &wb))
        return NULL;
    PyObject *result = NULL;
    if (rows < 0 || inner < 0 || wa < (inner + 63) / 64 || wb < 0) {
        PyErr_SetString(PyExc_ValueError, "or_product: inconsistent sizes");
        goto done;
    }
    if (!need(&a, rows * wa, "A") || !need(&b, inner * wb, "B") || !need(&out, rows * wb, "out"))
        goto done;
    if (rows && inner && wb) {
        uint64_t *table = malloc((size_t)256 * (size_t)wb * sizeof(uint64_t));
        if (!table) {
            PyErr_NoMemory();
            goto done;
        }
        Py_BEGIN_ALLOW_THREADS
        m4rm((const uint64_t *)a.buf, (const uint64_t *)b.buf, (uint64_t *)out.buf, rows,
             inner, wa, wb, table);
        Py_END_ALLOW_THREADS
        free(table);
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
    "Bit-packed boolean matrix product (method of the Four Russians).", -1, methods,
};

PyMODINIT_FUNC PyInit__bitkernel(void) { return PyModule_Create(&module); }
