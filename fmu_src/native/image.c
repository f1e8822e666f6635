/* image.c - versioned state images with a checksum; part of the one-unit kernel (fieldahrs_kernel.c).
 *
 * The library's state image of an estimator (fieldahrs/image.py is the Python reference, which
 * makes the same bytes): the native FMU's image idea (fmu_src/AttitudeEstimatorNative/fmustate.c)
 * for the estimator alone.  Layout, every integer little-endian:
 *
 *     8 bytes  magic "FAHRSLIB"
 *     u32      image format version (FA_IMAGE_FORMAT)
 *     u32      method id (FA_METHOD_FM, ...)
 *     u32      status bits of the last step
 *     u32      number k of state vectors
 *     u32 x k  their sizes (the kernel layout: FM_STATE_SIZE, BIAS_STATE_SIZE for FM)
 *     f64 ...  the vectors' numbers in that order, IEEE-754 bits
 *     u64      FNV-1a (64 bit) of every byte before it
 *
 * fa_image_unpack checks everything (size, magic, checksum, version, method, layout) before it
 * writes anything: a refused image leaves the vectors as they were. */
#include <string.h>

#include "fieldahrs_kernel.h"

static const unsigned char FA_IMAGE_MAGIC[8] = {'F', 'A', 'H', 'R', 'S', 'L', 'I', 'B'};

FA_FUNC uint64_t fa__image_fnv1a(const unsigned char *p, int64_t n)
{
    uint64_t h = 14695981039346656037ULL;
    int64_t i;
    for (i = 0; i < n; i++) {
        h ^= p[i];
        h *= 1099511628211ULL;
    }
    return h;
}

FA_FUNC void fa__image_put(unsigned char **p, uint64_t x, int n)
{
    int i;
    for (i = 0; i < n; i++)
        *(*p)++ = (unsigned char)(x >> (8 * i));
}

FA_FUNC uint64_t fa__image_take(const unsigned char **p, int n)
{
    uint64_t x = 0;
    int i;
    for (i = 0; i < n; i++)
        x |= (uint64_t)*(*p)++ << (8 * i);
    return x;
}

FA_API int64_t fa_image_size(int nvec, const int *sizes)
{
    int64_t n = 8 + 4 * 4 + 4 * (int64_t)nvec + 8;
    int i;
    for (i = 0; i < nvec; i++)
        n += 8 * (int64_t)sizes[i];
    return n;
}

FA_API int64_t fa_image_pack(int method, int status, int nvec, const int *sizes, const double *const *vecs,
                             unsigned char *out, int64_t cap)
{
    unsigned char *p = out;
    uint64_t bits;
    int i, j;
    int64_t n = fa_image_size(nvec, sizes);
    if (cap < n)
        return -1;
    memcpy(p, FA_IMAGE_MAGIC, 8);
    p += 8;
    fa__image_put(&p, FA_IMAGE_FORMAT, 4);
    fa__image_put(&p, (uint32_t)method, 4);
    fa__image_put(&p, (uint32_t)status, 4);
    fa__image_put(&p, (uint32_t)nvec, 4);
    for (i = 0; i < nvec; i++)
        fa__image_put(&p, (uint32_t)sizes[i], 4);
    for (i = 0; i < nvec; i++) {
        for (j = 0; j < sizes[i]; j++) {
            memcpy(&bits, &vecs[i][j], 8);
            fa__image_put(&p, bits, 8);
        }
    }
    fa__image_put(&p, fa__image_fnv1a(out, (int64_t)(p - out)), 8);
    return n;
}

FA_API int fa_image_unpack(int method, int nvec, const int *sizes, double *const *vecs, int *status,
                           const unsigned char *in, int64_t n)
{
    const unsigned char *p, *end;
    uint64_t bits;
    int i, j;
    if (in == NULL || n != fa_image_size(nvec, sizes))
        return FA_IMAGE_E_SIZE;
    if (memcmp(in, FA_IMAGE_MAGIC, 8) != 0)
        return FA_IMAGE_E_MAGIC;
    end = in + n - 8;
    p = end;
    if (fa__image_fnv1a(in, n - 8) != fa__image_take(&p, 8))
        return FA_IMAGE_E_CHECKSUM;
    p = in + 8;
    if (fa__image_take(&p, 4) != FA_IMAGE_FORMAT)
        return FA_IMAGE_E_VERSION;
    if (fa__image_take(&p, 4) != (uint32_t)method)
        return FA_IMAGE_E_METHOD;
    p += 4; /* status, taken last */
    if (fa__image_take(&p, 4) != (uint32_t)nvec)
        return FA_IMAGE_E_LAYOUT;
    for (i = 0; i < nvec; i++)
        if (fa__image_take(&p, 4) != (uint32_t)sizes[i])
            return FA_IMAGE_E_LAYOUT;
    /* valid: now write */
    for (i = 0; i < nvec; i++) {
        for (j = 0; j < sizes[i]; j++) {
            bits = fa__image_take(&p, 8);
            memcpy(&vecs[i][j], &bits, 8);
        }
    }
    p = in + 8 + 8;
    *status = (int)(uint32_t)fa__image_take(&p, 4);
    return 0;
}
