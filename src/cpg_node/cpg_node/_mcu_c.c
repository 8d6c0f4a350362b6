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
 */

#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <stdint.h>
#include <string.h>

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
} Firmware;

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
    f->frequency = (uint32_t)frequency;
    for (int k = 0; k < f->n_osc * INPUTS; k++) {
        f->bias[k / INPUTS][k % INPUTS] = (uint32_t)bias[k];
    }
    for (int i = 0; i < f->n_osc; i++) {
        f->target[i] = (int32_t)target[i];
    }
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
    for (int i = 0; i < f->n_osc; i++) {
        f->theta[i] = (uint32_t)theta[i];
        f->r[i] = (int32_t)r[i];
        f->v[i] = (int32_t)v[i];
    }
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
    for (int i = 0; i < f->n_osc; i++) {
        theta[i] = f->theta[i];
        r[i] = f->r[i];
        v[i] = f->v[i];
    }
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
    for (int i = 0; i < f->n_osc / 2; i++) {
        out[i] = setpoint_raw(f, i);
    }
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
    step_into(f, view.buf);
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
    for (Py_ssize_t k = 0, n = view.shape[0]; k < n; k++) {
        step_into(f, out + k * (f->n_osc / 2));
    }
    PyBuffer_Release(&view);
    Py_RETURN_NONE;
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
