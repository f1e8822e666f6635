/* fmustate.c - the FMU states of the AttitudeEstimator model (see model.h): FA_STATE_SLOTS slots
 * in the instance (getting one allocates nothing) and their serialised image. */
#include <stdio.h>
#include <string.h>

#include "model.h"

/* ------------------------------------------------------------------ FMU states */
static int fa__slot(fa_model *m, const void *state)
{
    int i;
    for (i = 0; i < FA_STATE_SLOTS; i++)
        if (state == (const void *)&m->slots[i] && m->slot_used[i])
            return i;
    return -1;
}

static int fa__free_slot(fa_model *m)
{
    int i;
    for (i = 0; i < FA_STATE_SLOTS; i++)
        if (!m->slot_used[i])
            return i;
    LOG_ERROR(m, "no free FMU state slot: an instance holds at most %d FMU states (free one first)",
              FA_STATE_SLOTS);
    return -1;
}

fa_status fa_model_get_state(fa_model *m, void **state)
{
    int i = *state == NULL ? fa__free_slot(m) : fa__slot(m, *state);
    if (i < 0) {
        if (*state != NULL)
            LOG_ERROR(m, "GetFMUstate: not an FMU state of this instance");
        return FA_ERROR;
    }
    m->slots[i] = m->s;
    m->slot_used[i] = 1;
    *state = &m->slots[i];
    return FA_OK;
}

fa_status fa_model_set_state(fa_model *m, const void *state)
{
    int i = fa__slot(m, state);
    if (i < 0) {
        LOG_ERROR(m, "refused an invalid FMU state (not an FMU state of this instance); the current state is kept");
        return FA_ERROR;
    }
    m->s = m->slots[i];
    return FA_OK;
}

fa_status fa_model_free_state(fa_model *m, void **state)
{
    int i;
    if (state == NULL || *state == NULL)
        return FA_OK;
    i = fa__slot(m, *state);
    if (i < 0) {
        LOG_ERROR(m, "FreeFMUstate: not an FMU state of this instance");
        return FA_ERROR;
    }
    m->slot_used[i] = 0;
    *state = NULL;
    return FA_OK;
}

/* The image: magic "FAHRSFMU", then little-endian u32: image version, kernel version, FA_NV,
 * FA_NFAULT, the method id (0: none running yet) and the sizes of its four vectors (xs, bs, prm,
 * bprm; 0 with no method), mode, tunable_dirty, faults_logged, started, then for each kind of
 * FA_FAULTS its sample count and episode (active, logged, samples, episodes, quiet); f64 (IEEE
 * bits): time, t_started, each episode's start, last and logged_at, v, applied_mag_ref, xs, bs,
 * prm, bprm (each of its method's size); the failure message
 * (FA_MSG_LEN bytes); then the u64 FNV-1a hash of everything before it.  An image is accepted only
 * by an instance whose parameter `method` is the image's method, with the same sizes. */
#define FA_IMAGE_VERSION 4
#define FA_IMAGE_U32 (13 + 6 * FA_NFAULT)
#define FA_IMAGE_HEAD (8 + 4 * 9)          /* magic and the u32 up to the vector sizes */
#define FA_IMAGE_SIZE(nvec) ((size_t)(8 + 4 * FA_IMAGE_U32 + 8 * (2 + 3 * FA_NFAULT + FA_NV + 3 + (nvec)) + FA_MSG_LEN + 8))
static const unsigned char FA_MAGIC[8] = {'F', 'A', 'H', 'R', 'S', 'F', 'M', 'U'};

/* the four vector sizes of a state (zeros before a method runs) */
static void fa__sizes(const fa_model_state *s, unsigned int n[4])
{
    const fa_method *me = s->method;
    n[0] = me ? (unsigned)me->xs_size : 0;
    n[1] = me ? (unsigned)me->bs_size : 0;
    n[2] = me ? (unsigned)me->prm_size : 0;
    n[3] = me ? (unsigned)me->bprm_size : 0;
}

fa_status fa_model_state_image_size(fa_model *m, const void *state, size_t *size)
{
    unsigned int n[4];
    int i = fa__slot(m, state);
    if (i < 0) {
        LOG_ERROR(m, "SerializedFMUstateSize: not an FMU state of this instance");
        return FA_ERROR;
    }
    fa__sizes(&m->slots[i], n);
    *size = FA_IMAGE_SIZE(n[0] + n[1] + n[2] + n[3]);
    return FA_OK;
}

static unsigned long long fa__fnv1a(const unsigned char *p, size_t n)
{
    unsigned long long h = 14695981039346656037ULL;
    size_t i;
    for (i = 0; i < n; i++) {
        h ^= p[i];
        h *= 1099511628211ULL;
    }
    return h;
}

static void fa__put(unsigned char **p, unsigned long long x, int n)
{
    int i;
    for (i = 0; i < n; i++)
        *(*p)++ = (unsigned char)(x >> (8 * i));
}

static unsigned long long fa__take(const unsigned char **p, int n)
{
    unsigned long long x = 0;
    int i;
    for (i = 0; i < n; i++)
        x |= (unsigned long long)*(*p)++ << (8 * i);
    return x;
}

static void fa__put_f64(unsigned char **p, const double *a, int n)
{
    unsigned long long bits;
    int i;
    for (i = 0; i < n; i++) {
        memcpy(&bits, &a[i], 8);
        fa__put(p, bits, 8);
    }
}

static void fa__take_f64(const unsigned char **p, double *a, int n)
{
    unsigned long long bits;
    int i;
    for (i = 0; i < n; i++) {
        bits = fa__take(p, 8);
        memcpy(&a[i], &bits, 8);
    }
}

fa_status fa_model_serialize(fa_model *m, const void *state, unsigned char *bytes, size_t size)
{
    const fa_model_state *s;
    unsigned char *p = bytes;
    unsigned int n[4];
    size_t need;
    int i = fa__slot(m, state);
    if (i < 0) {
        LOG_ERROR(m, "SerializeFMUstate: not an FMU state of this instance");
        return FA_ERROR;
    }
    s = &m->slots[i];
    fa__sizes(s, n);
    need = FA_IMAGE_SIZE(n[0] + n[1] + n[2] + n[3]);
    if (bytes == NULL || size < need) {
        LOG_ERROR(m, "SerializeFMUstate: %u bytes given, the image needs %u", (unsigned)size, (unsigned)need);
        return FA_ERROR;
    }
    memcpy(p, FA_MAGIC, 8);
    p += 8;
    fa__put(&p, FA_IMAGE_VERSION, 4);
    fa__put(&p, FA_KERNEL_VERSION, 4);
    fa__put(&p, FA_NV, 4);
    fa__put(&p, FA_NFAULT, 4);
    fa__put(&p, s->method ? (unsigned)s->method->id : 0u, 4);
    for (i = 0; i < 4; i++)
        fa__put(&p, n[i], 4);
    fa__put(&p, (unsigned)s->mode, 4);
    fa__put(&p, (unsigned)s->tunable_dirty, 4);
    fa__put(&p, (unsigned)s->faults_logged, 4);
    fa__put(&p, (unsigned)s->started, 4);
    for (i = 0; i < FA_NFAULT; i++) {
        const fa_episode *e = &s->episode[i];
        fa__put(&p, s->fault_count[i], 4);
        fa__put(&p, (unsigned)e->active, 4);
        fa__put(&p, (unsigned)e->logged, 4);
        fa__put(&p, e->samples, 4);
        fa__put(&p, e->episodes, 4);
        fa__put(&p, e->quiet, 4);
    }
    fa__put_f64(&p, &s->time, 1);
    fa__put_f64(&p, &s->t_started, 1);
    for (i = 0; i < FA_NFAULT; i++) {
        fa__put_f64(&p, &s->episode[i].start, 1);
        fa__put_f64(&p, &s->episode[i].last, 1);
        fa__put_f64(&p, &s->episode[i].logged_at, 1);
    }
    fa__put_f64(&p, s->v, FA_NV);
    fa__put_f64(&p, s->applied_mag_ref, 3);
    fa__put_f64(&p, s->xs, (int)n[0]);
    fa__put_f64(&p, s->bs, (int)n[1]);
    fa__put_f64(&p, s->prm, (int)n[2]);
    fa__put_f64(&p, s->bprm, (int)n[3]);
    memcpy(p, s->failed, FA_MSG_LEN);
    p += FA_MSG_LEN;
    fa__put(&p, fa__fnv1a(bytes, (size_t)(p - bytes)), 8);
    return FA_OK;
}

fa_status fa_model_deserialize(fa_model *m, const unsigned char *bytes, size_t size, void **state)
{
    static const unsigned long long layout[4] = {FA_IMAGE_VERSION, FA_KERNEL_VERSION, FA_NV, FA_NFAULT};
    const unsigned char *p = bytes;
    fa_model_state s;
    const fa_method *me = NULL;
    unsigned long long x, id = 0, n[4] = {0, 0, 0, 0};
    int i, slot;
    const char *why = NULL;
    char detail[160];
    detail[0] = '\0';
    if (bytes == NULL || size < FA_IMAGE_HEAD)
        why = "wrong size";
    else if (memcmp(bytes, FA_MAGIC, 8) != 0)
        why = "not an AttitudeEstimator state image";
    if (why == NULL) {
        p = bytes + 8;
        for (i = 0; i < 4 && why == NULL; i++)
            if (fa__take(&p, 4) != layout[i])
                why = "made by another version of the FMU (image version or kernel layout)";
    }
    if (why == NULL) {
        id = fa__take(&p, 4);
        for (i = 0; i < 4; i++)
            if ((n[i] = fa__take(&p, 4)) > FA_MAX_VECTOR)
                why = "made by another version of the FMU (vector sizes)";
    }
    if (why == NULL && size != FA_IMAGE_SIZE(n[0] + n[1] + n[2] + n[3]))
        why = "wrong size";
    else if (why == NULL && fa__fnv1a(bytes, size - 8) != (p = bytes + size - 8, fa__take(&p, 8)))
        why = "checksum mismatch (corrupted)";
    if (why == NULL && id != 0) {      /* the image's method: registered, same sizes, the instance's */
        me = fa_method_find((int)id);
        if (me == NULL || (unsigned long long)me->xs_size != n[0] || (unsigned long long)me->bs_size != n[1] ||
            (unsigned long long)me->prm_size != n[2] || (unsigned long long)me->bprm_size != n[3]) {
            why = detail;
            snprintf(detail, sizeof detail, "an image of method %u, which this FMU %s", (unsigned)id,
                     me == NULL ? "does not run" : "runs with other vector sizes");
        } else if (m->s.v[FA_V_method] != (double)id) {
            why = detail;
            snprintf(detail, sizeof detail, "an image of method %u (%s); this instance is configured for method %.17g",
                     (unsigned)id, me->name, m->s.v[FA_V_method]);
        }
    } else if (why == NULL && (n[0] | n[1] | n[2] | n[3]) != 0)
        why = "inconsistent content (vectors without a method)";
    if (why == NULL) {
        memset(&s, 0, sizeof s);
        p = bytes + FA_IMAGE_HEAD;
        x = fa__take(&p, 4);
        s.mode = (int)x;
        s.method = me;
        s.tunable_dirty = (int)fa__take(&p, 4);
        s.faults_logged = (int)fa__take(&p, 4);
        s.started = (int)fa__take(&p, 4);
        for (i = 0; i < FA_NFAULT; i++) {
            fa_episode *e = &s.episode[i];
            s.fault_count[i] = (unsigned int)fa__take(&p, 4);
            e->active = (int)fa__take(&p, 4);
            e->logged = (int)fa__take(&p, 4);
            e->samples = (unsigned int)fa__take(&p, 4);
            e->episodes = (unsigned int)fa__take(&p, 4);
            e->quiet = (unsigned int)fa__take(&p, 4);
        }
        fa__take_f64(&p, &s.time, 1);
        fa__take_f64(&p, &s.t_started, 1);
        for (i = 0; i < FA_NFAULT; i++) {
            fa__take_f64(&p, &s.episode[i].start, 1);
            fa__take_f64(&p, &s.episode[i].last, 1);
            fa__take_f64(&p, &s.episode[i].logged_at, 1);
        }
        fa__take_f64(&p, s.v, FA_NV);
        fa__take_f64(&p, s.applied_mag_ref, 3);
        fa__take_f64(&p, s.xs, (int)n[0]);
        fa__take_f64(&p, s.bs, (int)n[1]);
        fa__take_f64(&p, s.prm, (int)n[2]);
        fa__take_f64(&p, s.bprm, (int)n[3]);
        memcpy(s.failed, p, FA_MSG_LEN);
        s.failed[FA_MSG_LEN - 1] = '\0';
        if (x > FA_MODE_FAILED || (x == FA_MODE_STEP && me == NULL) ||
            (me != NULL && x != FA_MODE_STEP && x != FA_MODE_TERMINATED) ||
            (me != NULL && s.v[FA_V_method] != (double)me->id))
            why = "inconsistent content";
    }
    if (why != NULL) {
        LOG_ERROR(m, "refused an invalid FMU state (%s); the current state is kept", why);
        return FA_ERROR;
    }
    slot = (*state != NULL) ? fa__slot(m, *state) : fa__free_slot(m);   /* an existing one is overwritten */
    if (slot < 0)
        return FA_ERROR;
    m->slots[slot] = s;
    m->slot_used[slot] = 1;
    *state = &m->slots[slot];
    return FA_OK;
}
