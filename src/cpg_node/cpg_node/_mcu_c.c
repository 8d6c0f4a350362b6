/* cpg_node._mcu_c: the head MCU's integer CPG program in C, as its firmware is written.
 *
 * The same program as cpg_node.fixed_point.NumpyFirmware, whose module docstring
 * defines the number formats, the Euler step and the rounding. Here every value
 * has the width of its MCU register: phases, phase biases and the frequency
 * increment are uint32_t turn fractions, which wrap modulo 2^32 by themselves;
 * amplitudes r, velocities v, targets R, raw setpoints, coupling gains and the
 * Q2.30 sine table are int32_t; products and sums are int64_t. The numpy
 * reference holds the same values in int64 and masks the phases; as every value
 * fits its register (inputs are range-checked on entry, the step keeps r and v
 * far inside int32 for every valid gait), both compute the same bits, which the
 * package tests check tick by tick.
 *
 * One call per 10 ms tick, step(setpoints_rad), integrates and writes the
 * float64 setpoints [rad] of the new state, so the emulator's tick costs one C
 * call; step_rows(rows) does the same for a run of ticks in one call (one row
 * per tick: the lockstep batches between two gait changes). Storage is static,
 * sized for MAX_OSCILLATORS, as on the MCU.
 *
 * The MCU's crystal (start_clock): a POSIX thread that never takes Python's lock, as the MCU's timer
 * interrupt: it sleeps to absolute deadlines on CLOCK_MONOTONIC (clock_nanosleep TIMER_ABSTIME), in
 * SCHED_FIFO where the system allows it, steps the registers once per period and queues the tick (its
 * wake-up time and error, the ticks it missed before it, the setpoints) for take_ticks, which the node's
 * Python thread drains to publish them. A whole period lost (the machine stopped the thread) is counted
 * as missed and the deadlines start again from now, as the Python loop did. Every method that reads or
 * writes the registers holds the firmware's mutex, so a gait set from Python applies between two ticks.
 */

#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <errno.h>
#include <pthread.h>
#include <sched.h>
#include <stdint.h>
#include <string.h>
#include <time.h>

/* Rounding shifts rely on >> of a negative int64_t flooring (arithmetic shift),
   which C leaves to the implementation: refuse to build where it does not. */
_Static_assert(((int64_t)-3 >> 1) == -2, "right shift of negative integers must be arithmetic");

enum {
    MAX_OSCILLATORS = 64,
    INPUTS = 3,           /* cpg_node.model.MAX_INPUTS: senders per oscillator, padded */
    TABLE_BITS = 12,
    TABLE_SIZE = 1 << TABLE_BITS,
    INTERP_BITS = 32 - TABLE_BITS,
    SINE_BITS = 30,       /* Q2.30 */
    GAIN_BITS = 16,       /* Q16.16 */
};

#define INTERP_MASK ((UINT32_C(1) << INTERP_BITS) - 1)
#define INTERP_HALF (INT64_C(1) << (INTERP_BITS - 1))
#define SINE_HALF (INT64_C(1) << (SINE_BITS - 1))
#define GAIN_HALF (INT64_C(1) << (GAIN_BITS - 1))
#define QUARTER_TURN (UINT32_C(1) << 30)
#define SETPOINT_SCALE 16777216.0 /* 2^24 raw units per rad: Q8.24 */
#define MAX_JOINTS (MAX_OSCILLATORS / 2)

typedef struct {
    int64_t wake_ns;  /* CLOCK_MONOTONIC when the thread woke for this tick */
    int64_t error_ns; /* wake_ns - its deadline */
    int64_t missed;   /* whole periods lost just before this tick */
    double setpoints[MAX_JOINTS];
} TickEvent;

typedef struct {
    pthread_t thread;
    int running;
    volatile int stop;
    int64_t period_ns;
    int priority;      /* asked for; 0: normal scheduling */
    int sched_error;   /* 0: SCHED_FIFO granted; else the errno of pthread_setschedparam (or -1: not asked) */
    int started;       /* the thread has set its scheduling (sched_error is valid) */
    pthread_mutex_t queue_lock;
    pthread_cond_t queue_cond;
    TickEvent *ring;
    TickEvent *taken; /* take_ticks' copy of the queue (one consumer) */
    int capacity, head, count;
    int64_t dropped;   /* ticks overwritten before take_ticks took them */
} Clock;

typedef struct {
    PyObject_HEAD
    int n_osc; /* 2N: left chain 0..N-1, right chain N..2N-1 */
    /* topology and amplitude gains, fixed at construction */
    uint8_t sender[MAX_OSCILLATORS][INPUTS];
    int32_t gain[MAX_OSCILLATORS][INPUTS]; /* turn/tick per unit sine (Q0.32 per Q2.30) */
    int32_t k_a, k_b;                      /* Q16.16 */
    int32_t sine[TABLE_SIZE + 1];          /* Q2.30, guard entry = entry 0 */
    /* the gait, converted by the caller */
    uint32_t frequency; /* turn/tick */
    uint32_t bias[MAX_OSCILLATORS][INPUTS]; /* φ_ij, turn */
    int32_t target[MAX_OSCILLATORS];        /* R_i, Q8.24 rad */
    /* state */
    uint32_t theta[MAX_OSCILLATORS]; /* turn */
    int32_t r[MAX_OSCILLATORS];      /* Q8.24 rad */
    int32_t v[MAX_OSCILLATORS];      /* Q8.24 rad/tick */
    pthread_mutex_t lock;            /* the registers: the clock thread against Python's calls */
    Clock clock;
} Firmware;

#define LOCKED(f, statement)                 \
    do {                                     \
        pthread_mutex_lock(&(f)->lock);      \
        statement;                           \
        pthread_mutex_unlock(&(f)->lock);    \
    } while (0)

static int32_t
sin_q30(const int32_t *sine, uint32_t phase)
{
    uint32_t index = phase >> INTERP_BITS;
    int32_t low = sine[index];
    int64_t slope = (int64_t)sine[index + 1] - low;
    return low + (int32_t)((slope * (int64_t)(phase & INTERP_MASK) + INTERP_HALF) >> INTERP_BITS);
}

static void
euler_step(Firmware *f)
{
    uint32_t theta[MAX_OSCILLATORS]; /* every right-hand side reads the old state */
    for (int i = 0; i < f->n_osc; i++) {
        int64_t coupling = 0;
        for (int k = 0; k < INPUTS; k++) {
            uint32_t phase_error = f->theta[f->sender[i][k]] - f->theta[i] - f->bias[i][k];
            coupling += (int64_t)f->gain[i][k] * sin_q30(f->sine, phase_error);
        }
        theta[i] = f->theta[i] + f->frequency + (uint32_t)((coupling + SINE_HALF) >> SINE_BITS);
    }
    memcpy(f->theta, theta, sizeof(uint32_t) * (size_t)f->n_osc);
    for (int i = 0; i < f->n_osc; i++) {
        int32_t r = f->r[i], v = f->v[i];
        f->r[i] = (int32_t)((int64_t)r + v);
        f->v[i] = v + (int32_t)(((int64_t)f->k_b * ((int64_t)f->target[i] - r) - (int64_t)f->k_a * v + GAIN_HALF)
                                >> GAIN_BITS);
    }
}

/* φ_i = x_i − x_{N+i}, x = r + r·cos θ, of joint i in Q8.24 rad. */
static int32_t
setpoint_raw(const Firmware *f, int i)
{
    int right = i + f->n_osc / 2;
    int64_t cos_left = sin_q30(f->sine, f->theta[i] + QUARTER_TURN);
    int64_t cos_right = sin_q30(f->sine, f->theta[right] + QUARTER_TURN);
    int64_t x_left = f->r[i] + ((f->r[i] * cos_left + SINE_HALF) >> SINE_BITS);
    int64_t x_right = f->r[right] + ((f->r[right] * cos_right + SINE_HALF) >> SINE_BITS);
    return (int32_t)(x_left - x_right);
}

/* A C-contiguous buffer of exactly n 8-byte items whose format is one of `formats`
   ("lq": int64, "d": float64), as numpy arrays of those dtypes export; writable if asked. */
static int
get_buffer(PyObject *obj, Py_ssize_t n, const char *formats, int writable, const char *name, Py_buffer *view)
{
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(obj, view, flags) < 0) {
        return -1;
    }
    const char *format = view->format;
    if (view->itemsize == 8 && view->len == n * 8 && format[0] != '\0' && format[1] == '\0'
        && strchr(formats, format[0]) != NULL) {
        return 0;
    }
    PyErr_Format(PyExc_ValueError, "%s must be a contiguous %s array of %zd items", name,
                 formats[0] == 'd' ? "float64" : "int64", n);
    PyBuffer_Release(view);
    return -1;
}

/* Copies n int64 items of obj into out, each checked to lie in [low, high]. */
static int
read_int64(PyObject *obj, Py_ssize_t n, int64_t low, int64_t high, const char *name, int64_t *out)
{
    Py_buffer view;
    if (get_buffer(obj, n, "lq", 0, name, &view) < 0) {
        return -1;
    }
    memcpy(out, view.buf, (size_t)n * sizeof(int64_t));
    PyBuffer_Release(&view);
    for (Py_ssize_t k = 0; k < n; k++) {
        if (out[k] < low || out[k] > high) {
            PyErr_Format(PyExc_ValueError, "%s[%zd] = %lld is outside its register, %lld..%lld", name, k,
                         (long long)out[k], (long long)low, (long long)high);
            return -1;
        }
    }
    return 0;
}

static int
check_nargs(Py_ssize_t nargs, Py_ssize_t expected, const char *method)
{
    if (nargs == expected) {
        return 0;
    }
    PyErr_Format(PyExc_TypeError, "%s() takes %zd arguments (%zd given)", method, expected, nargs);
    return -1;
}

static PyObject *
Firmware_new(PyTypeObject *type, PyObject *args, PyObject *kwargs)
{
    PyObject *senders, *gains, *sine;
    int n_joints;
    long long k_a, k_b;
    static char *keywords[] = {"n_joints", "senders", "gains", "k_a", "k_b", "sine_table", NULL};
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "iOOLLO:Firmware", keywords, &n_joints, &senders, &gains, &k_a,
                                     &k_b, &sine)) {
        return NULL;
    }
    if (n_joints < 1 || 2 * n_joints > MAX_OSCILLATORS) {
        return PyErr_Format(PyExc_ValueError, "n_joints = %d: the firmware has room for 1..%d joints", n_joints,
                            MAX_OSCILLATORS / 2);
    }
    if (k_a < INT32_MIN || k_a > INT32_MAX || k_b < INT32_MIN || k_b > INT32_MAX) {
        return PyErr_Format(PyExc_ValueError, "k_a = %lld, k_b = %lld must fit int32", k_a, k_b);
    }
    Firmware *f = (Firmware *)type->tp_alloc(type, 0); /* zeroed: gait and state all 0 */
    if (f == NULL) {
        return NULL;
    }
    pthread_mutex_init(&f->lock, NULL);
    f->n_osc = 2 * n_joints;
    f->k_a = (int32_t)k_a;
    f->k_b = (int32_t)k_b;
    Py_ssize_t n_inputs = (Py_ssize_t)f->n_osc * INPUTS;
    int64_t value[MAX_OSCILLATORS * INPUTS], table[TABLE_SIZE + 1];
    if (read_int64(senders, n_inputs, 0, f->n_osc - 1, "senders", value) < 0) {
        goto fail;
    }
    for (Py_ssize_t k = 0; k < n_inputs; k++) {
        f->sender[k / INPUTS][k % INPUTS] = (uint8_t)value[k];
    }
    if (read_int64(gains, n_inputs, INT32_MIN, INT32_MAX, "gains", value) < 0) {
        goto fail;
    }
    for (Py_ssize_t k = 0; k < n_inputs; k++) {
        f->gain[k / INPUTS][k % INPUTS] = (int32_t)value[k];
    }
    if (read_int64(sine, TABLE_SIZE + 1, -(INT64_C(1) << SINE_BITS), INT64_C(1) << SINE_BITS, "sine_table", table)
        < 0) {
        goto fail;
    }
    for (int k = 0; k <= TABLE_SIZE; k++) {
        f->sine[k] = (int32_t)table[k];
    }
    return (PyObject *)f;
fail:
    Py_DECREF(f);
    return NULL;
}

static PyObject *
Firmware_set_gait(Firmware *f, PyObject *const *args, Py_ssize_t nargs)
{
    if (check_nargs(nargs, 3, "set_gait") < 0) {
        return NULL;
    }
    long long frequency = PyLong_AsLongLong(args[0]);
    if (frequency == -1 && PyErr_Occurred()) {
        return NULL;
    }
    if (frequency < 0 || frequency > UINT32_MAX) {
        return PyErr_Format(PyExc_ValueError, "frequency_increment = %lld is outside its register, 0..%lu",
                            frequency, (unsigned long)UINT32_MAX);
    }
    int64_t bias[MAX_OSCILLATORS * INPUTS], target[MAX_OSCILLATORS];
    if (read_int64(args[1], (Py_ssize_t)f->n_osc * INPUTS, 0, UINT32_MAX, "bias", bias) < 0
        || read_int64(args[2], f->n_osc, INT32_MIN, INT32_MAX, "target", target) < 0) {
        return NULL;
    }
    pthread_mutex_lock(&f->lock);
    f->frequency = (uint32_t)frequency;
    for (int k = 0; k < f->n_osc * INPUTS; k++) {
        f->bias[k / INPUTS][k % INPUTS] = (uint32_t)bias[k];
    }
    for (int i = 0; i < f->n_osc; i++) {
        f->target[i] = (int32_t)target[i];
    }
    pthread_mutex_unlock(&f->lock);
    Py_RETURN_NONE;
}

static PyObject *
Firmware_load(Firmware *f, PyObject *const *args, Py_ssize_t nargs)
{
    if (check_nargs(nargs, 3, "load") < 0) {
        return NULL;
    }
    int64_t theta[MAX_OSCILLATORS], r[MAX_OSCILLATORS], v[MAX_OSCILLATORS];
    if (read_int64(args[0], f->n_osc, 0, UINT32_MAX, "theta", theta) < 0
        || read_int64(args[1], f->n_osc, INT32_MIN, INT32_MAX, "r", r) < 0
        || read_int64(args[2], f->n_osc, INT32_MIN, INT32_MAX, "v", v) < 0) {
        return NULL;
    }
    pthread_mutex_lock(&f->lock);
    for (int i = 0; i < f->n_osc; i++) {
        f->theta[i] = (uint32_t)theta[i];
        f->r[i] = (int32_t)r[i];
        f->v[i] = (int32_t)v[i];
    }
    pthread_mutex_unlock(&f->lock);
    Py_RETURN_NONE;
}

static PyObject *
Firmware_read_state(Firmware *f, PyObject *const *args, Py_ssize_t nargs)
{
    if (check_nargs(nargs, 3, "read_state") < 0) {
        return NULL;
    }
    static const char *names[3] = {"theta", "r", "v"};
    Py_buffer view[3];
    for (int k = 0; k < 3; k++) {
        if (get_buffer(args[k], f->n_osc, "lq", 1, names[k], &view[k]) < 0) {
            while (k--) {
                PyBuffer_Release(&view[k]);
            }
            return NULL;
        }
    }
    int64_t *theta = view[0].buf, *r = view[1].buf, *v = view[2].buf;
    pthread_mutex_lock(&f->lock);
    for (int i = 0; i < f->n_osc; i++) {
        theta[i] = f->theta[i];
        r[i] = f->r[i];
        v[i] = f->v[i];
    }
    pthread_mutex_unlock(&f->lock);
    for (int k = 0; k < 3; k++) {
        PyBuffer_Release(&view[k]);
    }
    Py_RETURN_NONE;
}

static PyObject *
Firmware_read_setpoints(Firmware *f, PyObject *raw)
{
    Py_buffer view;
    if (get_buffer(raw, f->n_osc / 2, "lq", 1, "raw", &view) < 0) {
        return NULL;
    }
    int64_t *out = view.buf;
    pthread_mutex_lock(&f->lock);
    for (int i = 0; i < f->n_osc / 2; i++) {
        out[i] = setpoint_raw(f, i);
    }
    pthread_mutex_unlock(&f->lock);
    PyBuffer_Release(&view);
    Py_RETURN_NONE;
}

/* One Euler step, then the setpoints of the new state [rad] into out[0 .. N-1]. */
static void
step_into(Firmware *f, double *out)
{
    euler_step(f);
    for (int i = 0; i < f->n_osc / 2; i++) {
        out[i] = setpoint_raw(f, i) / SETPOINT_SCALE;
    }
}

static PyObject *
Firmware_step(Firmware *f, PyObject *setpoints_rad)
{
    Py_buffer view;
    if (get_buffer(setpoints_rad, f->n_osc / 2, "d", 1, "setpoints_rad", &view) < 0) {
        return NULL;
    }
    LOCKED(f, step_into(f, view.buf));
    PyBuffer_Release(&view);
    Py_RETURN_NONE;
}

/* As step, once per row of a writable C-contiguous float64 buffer of shape (n, N), n >= 0:
   row k gets the setpoints after k + 1 steps, the same bits as n calls of step. */
static PyObject *
Firmware_step_rows(Firmware *f, PyObject *rows)
{
    Py_buffer view;
    Py_ssize_t row_bytes = (Py_ssize_t)(f->n_osc / 2) * (Py_ssize_t)sizeof(double);
    int ok = PyObject_GetBuffer(rows, &view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | PyBUF_WRITABLE) == 0;
    if (ok && (view.itemsize != (Py_ssize_t)sizeof(double) || view.format[0] != 'd' || view.format[1] != '\0'
               || view.ndim != 2 || view.shape[1] != f->n_osc / 2 || view.len != view.shape[0] * row_bytes)) {
        PyBuffer_Release(&view);
        ok = 0;
    }
    if (!ok) {
        /* also for a buffer that cannot be had at all (read-only, not contiguous): one message */
        PyErr_Clear();
        return PyErr_Format(PyExc_ValueError, "rows must be a writable C-contiguous float64 array of shape (n, %d)",
                            f->n_osc / 2);
    }
    double *out = view.buf;
    pthread_mutex_lock(&f->lock);
    for (Py_ssize_t k = 0, n = view.shape[0]; k < n; k++) {
        step_into(f, out + k * (f->n_osc / 2));
    }
    pthread_mutex_unlock(&f->lock);
    PyBuffer_Release(&view);
    Py_RETURN_NONE;
}


/* --- the crystal: a 10 ms timer thread that never takes Python's lock -------------------------------- */

static int64_t
monotonic_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static void *
clock_main(void *arg)
{
    Firmware *f = arg;
    Clock *c = &f->clock;
    int error = -1;
    if (c->priority > 0) {
        struct sched_param param = {.sched_priority = c->priority};
        error = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
    }
    pthread_mutex_lock(&c->queue_lock);
    c->sched_error = error;
    c->started = 1;
    pthread_cond_broadcast(&c->queue_cond);
    pthread_mutex_unlock(&c->queue_lock);
    int64_t deadline = monotonic_ns();
    while (!c->stop) {
        deadline += c->period_ns;
        int64_t missed = 0, delay = deadline - monotonic_ns();
        if (delay > 0) {
            struct timespec ts = {.tv_sec = deadline / 1000000000, .tv_nsec = deadline % 1000000000};
            while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR && !c->stop) {
            }
        } else if (delay < -c->period_ns) { /* a whole period lost: resynchronize */
            missed = -delay / c->period_ns;
            deadline = monotonic_ns();
        }
        if (c->stop) {
            break;
        }
        TickEvent event;
        event.wake_ns = monotonic_ns();
        event.error_ns = event.wake_ns - deadline;
        event.missed = missed;
        pthread_mutex_lock(&f->lock);
        step_into(f, event.setpoints);
        pthread_mutex_unlock(&f->lock);
        pthread_mutex_lock(&c->queue_lock);
        if (c->count == c->capacity) { /* nobody took them: the oldest goes */
            c->head = (c->head + 1) % c->capacity;
            c->count--;
            c->dropped++;
        }
        c->ring[(c->head + c->count) % c->capacity] = event;
        c->count++;
        pthread_cond_signal(&c->queue_cond);
        pthread_mutex_unlock(&c->queue_lock);
    }
    return NULL;
}

static void
clock_stop(Firmware *f)
{
    Clock *c = &f->clock;
    if (!c->running) {
        return;
    }
    c->stop = 1;
    pthread_join(c->thread, NULL);
    c->running = 0;
    pthread_mutex_destroy(&c->queue_lock);
    pthread_cond_destroy(&c->queue_cond);
    PyMem_RawFree(c->ring);
    PyMem_RawFree(c->taken);
    c->ring = c->taken = NULL;
}

static PyObject *
Firmware_start_clock(Firmware *f, PyObject *const *args, Py_ssize_t nargs)
{
    if (check_nargs(nargs, 3, "start_clock") < 0) {
        return NULL;
    }
    long long period = PyLong_AsLongLong(args[0]);
    long priority = PyLong_AsLong(args[1]);
    long capacity = PyLong_AsLong(args[2]);
    if (PyErr_Occurred()) {
        return NULL;
    }
    if (period < 1000 || period > 1000000000LL || priority < 0 || priority > 99 || capacity < 1 || capacity > 1000000) {
        return PyErr_Format(PyExc_ValueError, "start_clock(period_ns = %lld, priority = %ld, capacity = %ld): allowed "
                            "1e3..1e9 ns, 0..99, 1..1e6", period, priority, capacity);
    }
    Clock *c = &f->clock;
    if (c->running) {
        return PyErr_Format(PyExc_RuntimeError, "start_clock: the clock runs already");
    }
    c->ring = PyMem_RawMalloc(sizeof(TickEvent) * (size_t)capacity);
    c->taken = PyMem_RawMalloc(sizeof(TickEvent) * (size_t)capacity);
    if (c->ring == NULL || c->taken == NULL) {
        PyMem_RawFree(c->ring);
        PyMem_RawFree(c->taken);
        c->ring = c->taken = NULL;
        return PyErr_NoMemory();
    }
    c->capacity = (int)capacity;
    c->head = c->count = 0;
    c->dropped = 0;
    c->period_ns = period;
    c->priority = (int)priority;
    c->stop = c->started = 0;
    pthread_mutex_init(&c->queue_lock, NULL);
    pthread_cond_init(&c->queue_cond, NULL);
    int error = pthread_create(&c->thread, NULL, clock_main, f);
    if (error) {
        pthread_mutex_destroy(&c->queue_lock);
        pthread_cond_destroy(&c->queue_cond);
        PyMem_RawFree(c->ring);
        PyMem_RawFree(c->taken);
        c->ring = c->taken = NULL;
        errno = error;
        return PyErr_SetFromErrno(PyExc_OSError);
    }
    c->running = 1;
    Py_INCREF(f); /* the thread steps these registers: they live until stop_clock */
    int sched_error;
    Py_BEGIN_ALLOW_THREADS
    pthread_mutex_lock(&c->queue_lock);
    while (!c->started) {
        pthread_cond_wait(&c->queue_cond, &c->queue_lock);
    }
    sched_error = c->sched_error;
    pthread_mutex_unlock(&c->queue_lock);
    Py_END_ALLOW_THREADS
    if (sched_error == 0) {
        return PyUnicode_FromFormat("SCHED_FIFO priority %d", c->priority);
    }
    if (sched_error < 0) {
        return PyUnicode_FromString("normal scheduling (realtime_priority = 0)");
    }
    return PyUnicode_FromFormat("normal scheduling (SCHED_FIFO refused: %s)", strerror(sched_error));
}

static PyObject *
Firmware_stop_clock(Firmware *f, PyObject *Py_UNUSED(ignored))
{
    if (f->clock.running) {
        Py_BEGIN_ALLOW_THREADS
        clock_stop(f);
        Py_END_ALLOW_THREADS
        Py_DECREF(f);
    }
    Py_RETURN_NONE;
}

static PyObject *
Firmware_take_ticks(Firmware *f, PyObject *timeout_s)
{
    double timeout = PyFloat_AsDouble(timeout_s);
    if (timeout == -1.0 && PyErr_Occurred()) {
        return NULL;
    }
    Clock *c = &f->clock;
    if (!c->running) {
        return PyErr_Format(PyExc_RuntimeError, "take_ticks: the clock is not running (start_clock)");
    }
    TickEvent *events = c->taken;
    int n = 0;
    int64_t dropped;
    Py_BEGIN_ALLOW_THREADS
    struct timespec until;
    clock_gettime(CLOCK_REALTIME, &until); /* pthread_cond_timedwait's clock */
    int64_t end = (int64_t)until.tv_sec * 1000000000 + until.tv_nsec + (int64_t)(timeout * 1e9);
    until.tv_sec = end / 1000000000;
    until.tv_nsec = end % 1000000000;
    pthread_mutex_lock(&c->queue_lock);
    while (c->count == 0 && !c->stop) {
        if (pthread_cond_timedwait(&c->queue_cond, &c->queue_lock, &until) == ETIMEDOUT) {
            break;
        }
    }
    for (; c->count > 0; n++) {
        events[n] = c->ring[c->head];
        c->head = (c->head + 1) % c->capacity;
        c->count--;
    }
    dropped = c->dropped;
    c->dropped = 0;
    pthread_mutex_unlock(&c->queue_lock);
    Py_END_ALLOW_THREADS
    int joints = f->n_osc / 2;
    PyObject *list = PyList_New(n);
    for (int k = 0; list != NULL && k < n; k++) {
        PyObject *setpoints = PyTuple_New(joints);
        for (int j = 0; setpoints != NULL && j < joints; j++) {
            PyTuple_SET_ITEM(setpoints, j, PyFloat_FromDouble(events[k].setpoints[j]));
        }
        PyObject *item = setpoints == NULL ? NULL : Py_BuildValue("(LLLN)", (long long)events[k].wake_ns,
                                                                  (long long)events[k].error_ns,
                                                                  (long long)events[k].missed, setpoints);
        if (item == NULL) {
            Py_CLEAR(list);
            break;
        }
        PyList_SET_ITEM(list, k, item);
    }
    if (list == NULL) {
        return NULL;
    }
    return Py_BuildValue("(NL)", list, (long long)dropped);
}

static void
Firmware_dealloc(Firmware *f)
{
    /* a running clock holds a reference: it has stopped by the time the count reaches 0 */
    pthread_mutex_destroy(&f->lock);
    Py_TYPE(f)->tp_free((PyObject *)f);
}

static PyMethodDef Firmware_methods[] = {
    {"set_gait", (PyCFunction)(void (*)(void))Firmware_set_gait, METH_FASTCALL,
     "set_gait(frequency_increment, bias, target): the gait from the next step on (turn/tick; (2N, 3) turn; "
     "(2N,) Q8.24 rad)."},
    {"load", (PyCFunction)(void (*)(void))Firmware_load, METH_FASTCALL,
     "load(theta, r, v): set the state registers from int64 arrays of shape (2N,)."},
    {"read_state", (PyCFunction)(void (*)(void))Firmware_read_state, METH_FASTCALL,
     "read_state(theta, r, v): copy the state registers into int64 arrays of shape (2N,)."},
    {"read_setpoints", (PyCFunction)Firmware_read_setpoints, METH_O,
     "read_setpoints(raw): write the setpoints of the current state, Q8.24 rad, into an int64 array of shape (N,)."},
    {"step", (PyCFunction)Firmware_step, METH_O,
     "step(setpoints_rad): one 10 ms Euler step, then write the setpoints of the new state [rad] into a float64 "
     "array of shape (N,)."},
    {"step_rows", (PyCFunction)Firmware_step_rows, METH_O,
     "step_rows(rows): as step, once per row of a float64 array of shape (n, N): row k gets the setpoints [rad] "
     "after k + 1 steps (n = 0: nothing)."},
    {"start_clock", (PyCFunction)(void (*)(void))Firmware_start_clock, METH_FASTCALL,
     "start_clock(period_ns, priority, capacity) -> str: the crystal, a thread that steps the registers every "
     "period_ns on CLOCK_MONOTONIC's absolute deadlines without Python's lock (SCHED_FIFO at priority if "
     "allowed, 0: normal scheduling) and keeps up to capacity ticks for take_ticks; returns the scheduling it got."},
    {"stop_clock", (PyCFunction)Firmware_stop_clock, METH_NOARGS, "stop_clock(): stop the crystal and join it."},
    {"take_ticks", (PyCFunction)Firmware_take_ticks, METH_O,
     "take_ticks(timeout_s) -> (ticks, dropped): the ticks since the last call, waiting up to timeout_s for one "
     "without Python's lock; each (wake_ns CLOCK_MONOTONIC, wake error ns, periods missed before it, setpoints "
     "[rad]); dropped: ticks lost since the last call because nobody took them."},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject FirmwareType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "cpg_node._mcu_c.Firmware",
    .tp_doc = "Firmware(n_joints, senders, gains, k_a, k_b, sine_table): the MCU's registers and integer program.\n\n"
              "senders and gains are int64 arrays of shape (2N, 3) (gains in turn/tick per unit sine), k_a and k_b "
              "Q16.16, sine_table the 4097 Q2.30 entries of cpg_node.fixed_point.SINE_TABLE. The gait and the "
              "state start at 0 until set_gait and load.",
    .tp_basicsize = sizeof(Firmware),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_new = Firmware_new,
    .tp_dealloc = (destructor)Firmware_dealloc,
    .tp_methods = Firmware_methods,
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT,
    .m_name = "cpg_node._mcu_c",
    .m_doc = "The head MCU's integer CPG program in C (the default backend of cpg_node.fixed_point.FixedPointCpg).",
    .m_size = -1,
};

PyMODINIT_FUNC
PyInit__mcu_c(void)
{
    PyObject *m = PyModule_Create(&module);
    if (m != NULL && PyModule_AddType(m, &FirmwareType) < 0) {
        Py_CLEAR(m);
    }
    return m;
}
