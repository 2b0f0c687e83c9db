/**
 * @file startup.c
 * @brief STM32F4 start-up written for the project: vector table (core and device
 *        interrupts), reset handler (copy .data,
 *        zero .bss, enable the FPU), and fault handlers that record the cause in RAM that
 *        survives a reset (.noinit) before halting.
 */
#include <stdint.h>

#include "startup.h"

/* Linker-script symbols: the sections' bounds, as arrays of unknown size. */
extern uint32_t _estack[], _sidata[], _sdata[], _edata[], _sbss[], _ebss[];
int main(void);

__attribute__((section(".noinit"))) volatile fault_record_t fault_record;

#define SCB_CPACR (*(volatile uint32_t *)0xE000ED88U)
#define SCB_CFSR (*(volatile uint32_t *)0xE000ED28U)
#define SCB_HFSR (*(volatile uint32_t *)0xE000ED2CU)
#define SCB_BFAR (*(volatile uint32_t *)0xE000ED38U)

void Reset_Handler(void);
void Default_Handler(void);
void HardFault_Handler(void);
void MemManage_Handler(void);
void BusFault_Handler(void);
void UsageFault_Handler(void);

static void record_fault(uint32_t kind)
{
    fault_record.magic = FAULT_MAGIC;
    fault_record.kind = kind;
    fault_record.cfsr = SCB_CFSR;
    fault_record.hfsr = SCB_HFSR;
    fault_record.bfar = SCB_BFAR;
    for (;;) {
        __asm__ volatile("bkpt 0"); /* halt; the watchdog (when running) resets */
    }
}

void HardFault_Handler(void) { record_fault(FAULT_HARD); }
void MemManage_Handler(void) { record_fault(FAULT_MEMMANAGE); }
void BusFault_Handler(void) { record_fault(FAULT_BUS); }
void UsageFault_Handler(void) { record_fault(FAULT_USAGE); }
void Default_Handler(void) { record_fault(FAULT_UNEXPECTED_IRQ); }

/* Words between two linker symbols (addresses, not pointers into one object). */
static uint32_t words_between(const volatile void *start, const volatile void *end)
{
    return (uint32_t)(((uintptr_t)end - (uintptr_t)start) / sizeof(uint32_t));
}

void Reset_Handler(void)
{
    const uint32_t n_data = words_between(_sdata, _edata);
    const uint32_t n_bss = words_between(_sbss, _ebss);
    for (uint32_t i = 0U; i < n_data; i++) {
        _sdata[i] = _sidata[i];
    }
    for (uint32_t i = 0U; i < n_bss; i++) {
        _sbss[i] = 0U;
    }
    SCB_CPACR |= (0xFU << 20U); /* CP10, CP11: full access to the FPU */
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    (void)main();
    for (;;) {
        __asm__ volatile("wfi");
    }
}

typedef void (*vector_t)(void);

/* The device interrupts the HAL serves; an image without that driver (PIL) gets the default. */
void CAN1_RX0_IRQHandler(void) __attribute__((weak, alias("Default_Handler")));
void CAN1_SCE_IRQHandler(void) __attribute__((weak, alias("Default_Handler")));
void SysTick_Handler(void) __attribute__((weak, alias("Default_Handler")));

#define D Default_Handler
/* Cortex-M4 core vectors, then the STM32F405/407's 82 device interrupts (RM0090 table 61). */
__attribute__((section(".isr_vector"), used)) static const vector_t vectors[16 + 82] = {
    (vector_t)(uintptr_t)_estack, Reset_Handler, D, HardFault_Handler, MemManage_Handler,
    BusFault_Handler, UsageFault_Handler, 0, 0, 0, 0, D /* SVC */, D /* debug monitor */, 0,
    D /* PendSV */, SysTick_Handler,
    /*  0 */ D, D, D, D, D, D, D, D,
    /*  8 */ D, D, D, D, D, D, D, D,
    /* 16 */ D, D, D, D, CAN1_RX0_IRQHandler, D, CAN1_SCE_IRQHandler, D,
    /* 24 */ D, D, D, D, D, D, D, D,
    /* 32 */ D, D, D, D, D, D, D, D,
    /* 40 */ D, D, D, D, D, D, D, D,
    /* 48 */ D, D, D, D, D, D, D, D,
    /* 56 */ D, D, D, D, D, D, D, D,
    /* 64 */ D, D, D, D, D, D, D, D,
    /* 72 */ D, D, D, D, D, D, D, D,
    /* 80 */ D, D,
};
#undef D
