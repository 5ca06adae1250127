/*
 * The freestanding runtime of check.c on QEMU's mps2-an500 (a Cortex-M7):
 * the vector table, the reset handler (FPU on, .data copied, .bss zeroed,
 * then main), and the semihosting calls that print check.c's lines and end
 * QEMU with main's status (`-semihosting-config enable=on`). Built with
 * clang for thumbv7em-none-eabihf and linked with m7.ld and the Cortex-M7
 * build of libsocp_capi.a by `cargo xtask capi`; memcpy and memset come
 * from that library (Rust's compiler-builtins).
 */
#include <stdint.h>

int main(void);
void check_write(const char *line);
uint32_t check_ticks(void);
void reset(void);
void c_start(void);

extern uint32_t _sidata[], _sdata[], _edata[], _sbss[], _ebss[];

/* `bkpt 0xab`: QEMU's semihosting call, operation r0, argument block r1. */
static void semihost(uint32_t op, const void *arg) {
    register uint32_t r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
}

/* SYS_WRITE0: a NUL-terminated string to QEMU's console. */
void check_write(const char *line) {
    semihost(0x04, line);
}

/* SYS_EXIT_EXTENDED with ADP_Stopped_ApplicationExit: QEMU exits with `code`. */
static void exit_with(uint32_t code) {
    const uint32_t block[2] = {0x20026, code};
    semihost(0x20, block);
    for (;;) {
    }
}

/* SysTick's current value: it counts down, on the core clock, from
 * 2^24 - 1 and wraps (started in c_start, no interrupt). Under QEMU's
 * `-icount shift=0` a tick is 40 instructions (25 MHz core clock, one
 * instruction per virtual nanosecond), as the emulated controller counts. */
uint32_t check_ticks(void) {
    return *(volatile uint32_t *)0xE000E018u;
}

/* A fault ends the run with status 3 (main's own are 0 and 1). */
static void fault(void) {
    exit_with(3);
}

/* Exceptions 1-15 after the initial stack pointer (m7.ld's first word). */
__attribute__((section(".vector_table"), used)) static void (*const vectors[15])(void) = {
    reset, fault, fault, fault, fault, fault, 0, 0, 0, 0, fault, fault, 0, fault, fault,
};

/* Reset: grant the FPU (CPACR CP10, CP11) before any code that may use it,
 * then C. */
__asm__(".section .text.reset, \"ax\", %progbits\n"
        ".global reset\n"
        ".type reset, %function\n"
        ".thumb_func\n"
        "reset:\n"
        "    ldr r0, =0xE000ED88\n"
        "    ldr r1, [r0]\n"
        "    orr r1, r1, #0x00F00000\n"
        "    str r1, [r0]\n"
        "    dsb\n"
        "    isb\n"
        "    b c_start\n"
        ".ltorg\n");

void c_start(void) {
    const uint32_t *from = _sidata;
    for (uint32_t *to = _sdata; to < _edata;) {
        *to++ = *from++;
    }
    for (uint32_t *to = _sbss; to < _ebss;) {
        *to++ = 0;
    }
    *(volatile uint32_t *)0xE000E010u = 0;         /* SYST_CSR: off */
    *(volatile uint32_t *)0xE000E014u = 0xFFFFFFu; /* SYST_RVR: the full 24 bits */
    *(volatile uint32_t *)0xE000E018u = 0;         /* SYST_CVR: reload now */
    *(volatile uint32_t *)0xE000E010u = 5;         /* ENABLE | CLKSOURCE (core clock) */
    exit_with((uint32_t)main());
}
