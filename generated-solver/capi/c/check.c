/*
 * `cargo xtask capi`'s C side: solves three specs through the C interface
 * (libsocp_capi.a and the headers in generated-solver/include) and prints,
 * one line each, what the solves returned, bit for bit (hexadecimal IEEE
 * bits and FNV-1a hashes of whole vectors); xtask prints the same lines
 * from the Rust API and compares them. The misuse checks (NULL pointers, a
 * stage out of range, NaN and out-of-range parameters, an iteration limit
 * set from C) are checked here and end the program with status 1 when one
 * fails. The same file runs on the host (gcc, hosted) and on the emulated
 * Cortex-M7 (clang, freestanding, with `m7.c`).
 */
#include <stdint.h>

#include "landing_f32_n150.h"
#include "landing_n150.h"
#include "tiny_n3.h"

/* Where a finished line goes: stdout on the host; on the Cortex-M7
 * (SOCP_CHECK_BARE_METAL, `m7.c`) the semihosting console. No printf, so
 * that the same file builds freestanding. */
#ifdef SOCP_CHECK_BARE_METAL
void check_write(const char *line);
uint32_t check_ticks(void);
#else
#include <stdio.h>
static void check_write(const char *line) {
    fputs(line, stdout);
}
#endif

static char line[512];
static unsigned len = 0;

static void put(const char *s) {
    while (*s != '\0' && len + 2 < sizeof line) {
        line[len++] = *s++;
    }
}

static void put_hex(uint64_t v, int digits) {
    static const char hex[] = "0123456789abcdef";
    char buf[17];
    for (int i = digits - 1; i >= 0; i--) {
        buf[i] = hex[v & 0xf];
        v >>= 4;
    }
    buf[digits] = '\0';
    put(buf);
}

static void put_u32(uint32_t v) {
    char buf[11];
    int i = 10;
    buf[i] = '\0';
    do {
        buf[--i] = (char)('0' + v % 10);
        v /= 10;
    } while (v != 0);
    put(buf + i);
}

static void put_i32(int32_t v) {
    if (v < 0) {
        put("-");
        put_u32((uint32_t)(-(int64_t)v));
    } else {
        put_u32((uint32_t)v);
    }
}

static void end_line(void) {
    line[len++] = '\n';
    line[len] = '\0';
    check_write(line);
    len = 0;
}

static int failures = 0;

/* On the Cortex-M7, a line `m7 <what> ticks=N` with the SysTick ticks a
 * call took (`m7.c`; xtask turns them into instruction counts and leaves
 * these lines out of the comparison); nothing on the host. */
#ifdef SOCP_CHECK_BARE_METAL
#define TIMED(what, call)                                                                                              \
    do {                                                                                                               \
        uint32_t t0_ = check_ticks();                                                                                  \
        call;                                                                                                          \
        uint32_t t1_ = check_ticks();                                                                                  \
        put("m7 ");                                                                                                    \
        put(what);                                                                                                     \
        put(" ticks=");                                                                                                \
        put_u32((t0_ - t1_) & 0xFFFFFFu);                                                                              \
        end_line();                                                                                                    \
    } while (0)
#else
#define TIMED(what, call) call
#endif

static void expect(int ok, const char *what) {
    if (!ok) {
        put("FAIL ");
        put(what);
        end_line();
        failures++;
    }
}

static uint64_t bits64(double v) {
    union {
        double d;
        uint64_t u;
    } b = {.d = v};
    return b.u;
}

static uint32_t bits32(float v) {
    union {
        float f;
        uint32_t u;
    } b = {.f = v};
    return b.u;
}

static void put_bits64(double v) {
    put_hex(bits64(v), 16);
}

/* FNV-1a over `bytes` bytes, in memory order (little-endian on both ends). */
static uint64_t fnv(const void *data, uint32_t bytes) {
    const unsigned char *p = data;
    uint64_t h = 0xcbf29ce484222325ULL;
    for (uint32_t i = 0; i < bytes; i++) {
        h ^= p[i];
        h *= 0x100000001b3ULL;
    }
    return h;
}

static void print_info(const char *spec, const char *what, int32_t status, const socp_info *info) {
    put(spec);
    put(" ");
    put(what);
    put(" status=");
    put_i32(status);
    put(" it=");
    put_u32(info->iterations);
    put(" cost=");
    put_bits64(info->cost_primal);
    put(" res=");
    put_bits64(info->res_primal);
    end_line();
}

/* A progress callback: counts its calls and keeps the last iteration. */
static uint32_t progress_last = 0;

static void count_progress(const socp_info *info, void *user) {
    uint32_t *calls = user;
    (*calls)++;
    progress_last = info->iterations;
}

static void tiny(void) {
    tiny_n3_params p;
    socp_settings s;
    socp_info info;
    static double x[TINY_N3_N], sl[TINY_N3_M], z[TINY_N3_M];
    double u[2] = {0.0, 0.0}, speed = 0.0, effort = 0.0;

    expect(tiny_n3_default_params(&p) == SOCP_OK, "tiny_n3_default_params");
    expect(tiny_n3_default_settings(&s) == SOCP_OK, "tiny_n3_default_settings");
    int32_t st = tiny_n3_solve(&p, &s, &info);
    expect(st == SOCP_SOLVED && info.status == st, "tiny_n3 solves its defaults");
    print_info("tiny_n3", "defaults", st, &info);
    expect(tiny_n3_primal(x) == SOCP_OK && tiny_n3_slacks(sl) == SOCP_OK && tiny_n3_duals(z) == SOCP_OK,
           "tiny_n3 solution vectors");
    put("tiny_n3 vectors x=");
    put_hex(fnv(x, sizeof x), 16);
    put(" s=");
    put_hex(fnv(sl, sizeof sl), 16);
    put(" z=");
    put_hex(fnv(z, sizeof z), 16);
    end_line();
    expect(tiny_n3_var_u(TINY_N3_VAR_U_LAST, u) == SOCP_OK, "tiny_n3_var_u at its last stage");
    expect(tiny_n3_out_speed(3, &speed) == SOCP_OK && tiny_n3_out_effort(&effort) == SOCP_OK, "tiny_n3 outputs");
    put("tiny_n3 accessors u=");
    put_bits64(u[0]);
    put(",");
    put_bits64(u[1]);
    put(" speed3=");
    put_bits64(speed);
    put(" effort=");
    put_bits64(effort);
    end_line();

    /* the progress callback sees every iteration */
    uint32_t calls = 0;
    expect(socp_set_progress(count_progress, &calls) == SOCP_OK, "socp_set_progress");
    st = tiny_n3_solve(&p, &s, &info);
    expect(socp_set_progress(0, 0) == SOCP_OK, "socp_set_progress(NULL)");
    put("tiny_n3 progress calls=");
    put_u32(calls);
    put(" last=");
    put_u32(progress_last);
    put(" it=");
    put_u32(info.iterations);
    end_line();

    /* misuse: nothing is written, the codes say why */
    expect(tiny_n3_var_u(TINY_N3_VAR_U_LAST + 1, u) == SOCP_OUT_OF_RANGE, "a stage past the last is out of range");
    expect(tiny_n3_out_speed(4, &speed) == SOCP_OUT_OF_RANGE, "an output stage past the last is out of range");
    expect(tiny_n3_var_u(0, 0) == SOCP_NULL_ARGUMENT, "a NULL out pointer is refused");
    expect(tiny_n3_solve(0, &s, &info) == SOCP_NULL_ARGUMENT, "a NULL params pointer is refused");
    expect(tiny_n3_default_params(0) == SOCP_NULL_ARGUMENT, "NULL default params");
    tiny_n3_params bad = p;
    bad.dt = __builtin_nan("");
    expect(tiny_n3_solve(&bad, 0, &info) == SOCP_INVALID_PARAMETERS && info.status == SOCP_INVALID_PARAMETERS,
           "a NaN parameter is InvalidParameters");
    bad = p;
    bad.dt = 0.0; /* below its declared minimum, 0.001 */
    expect(tiny_n3_solve(&bad, 0, 0) == SOCP_INVALID_PARAMETERS, "an out-of-range parameter");

    /* settings from C reach the solver */
    s.max_iter = 3;
    st = tiny_n3_solve(&p, &s, &info);
    expect(st == SOCP_MAX_ITERATIONS, "max_iter = 3 stops at the iteration limit");
    print_info("tiny_n3", "max_iter3", st, &info);
}

static void landing(void) {
    landing_n150_params p;
    socp_info info;
    static double x[LANDING_N150_N];
    double u[2] = {0.0, 0.0}, propellant = 0.0, thrust0 = 0.0, rf[2] = {0.0, 0.0};

    expect(landing_n150_default_params(&p) == SOCP_OK, "landing_n150_default_params");
    p.r0[0] += 250.0; /* a divert, to solve something other than the defaults */
    int32_t st;
    TIMED("landing_n150_solve", st = landing_n150_solve(&p, 0, &info));
    expect(st == SOCP_SOLVED, "landing_n150 solves a divert");
    print_info("landing_n150", "divert", st, &info);
    expect(landing_n150_primal(x) == SOCP_OK, "landing_n150_primal");
    expect(landing_n150_var_u(LANDING_N150_VAR_U_FIRST, u) == SOCP_OK, "landing_n150_var_u");
    expect(landing_n150_out_propellant(&propellant) == SOCP_OK && landing_n150_out_thrust(0, &thrust0) == SOCP_OK &&
               landing_n150_out_final_position(rf) == SOCP_OK,
           "landing_n150 outputs");
    put("landing_n150 vectors x=");
    put_hex(fnv(x, sizeof x), 16);
    end_line();
    put("landing_n150 accessors u0=");
    put_bits64(u[0]);
    put(",");
    put_bits64(u[1]);
    put(" propellant=");
    put_bits64(propellant);
    put(" thrust0=");
    put_bits64(thrust0);
    put(" rf=");
    put_bits64(rf[0]);
    put(",");
    put_bits64(rf[1]);
    end_line();
}

static void landing_f32(void) {
    landing_f32_n150_params p;
    socp_settings s;
    socp_info info;
    static float x[LANDING_F32_N150_N];
    float propellant = 0.0f;

    expect(landing_f32_n150_default_params(&p) == SOCP_OK, "landing_f32_n150_default_params");
    expect(landing_f32_n150_default_settings(&s) == SOCP_OK, "landing_f32_n150_default_settings");
    expect(s.tol_feas == (double)1e-6f, "an f32 spec's default settings are f32's, widened");
    int32_t st;
    TIMED("landing_f32_n150_solve", st = landing_f32_n150_solve(&p, &s, &info));
    expect(st == SOCP_SOLVED || st == SOCP_ALMOST_SOLVED, "landing_f32_n150 solves its defaults");
    print_info("landing_f32_n150", "defaults", st, &info);
    expect(landing_f32_n150_primal(x) == SOCP_OK, "landing_f32_n150_primal");
    expect(landing_f32_n150_out_propellant(&propellant) == SOCP_OK, "landing_f32_n150_out_propellant");
    put("landing_f32_n150 vectors x=");
    put_hex(fnv(x, sizeof x), 16);
    put(" propellant=");
    put_hex(bits32(propellant), 8);
    end_line();
}

int main(void) {
    put("sizes settings=");
    put_u32(sizeof(socp_settings));
    put(" info=");
    put_u32(sizeof(socp_info));
    put(" tiny_n3_params=");
    put_u32(sizeof(tiny_n3_params));
    put(" landing_n150_params=");
    put_u32(sizeof(landing_n150_params));
    put(" landing_f32_n150_params=");
    put_u32(sizeof(landing_f32_n150_params));
    end_line();
    tiny();
    landing();
    landing_f32();
    if (failures != 0) {
        put_i32(failures);
        put(" check(s) failed");
        end_line();
        return 1;
    }
    return 0;
}
