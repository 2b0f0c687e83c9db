/**
 * @file stm32f4.h
 * @brief The STM32F405/407 registers this backend uses, written from the reference manual
 *        RM0090 (no vendor headers). Offsets are checked at compile time.
 *
 * Only the blocks the HAL touches are described: RCC, FLASH, PWR, GPIO, USART, TIM5, IWDG,
 * bxCAN (CAN1), DBGMCU_APB1_FZ, and of the Cortex-M4 the NVIC, the SysTick and the system
 * control block's SCB_ICSR and SCB_SHPR3. Every register is volatile.
 */
#ifndef STM32F4_H
#define STM32F4_H

#include <stddef.h>
#include <stdint.h>

#include "ctl_config.h" /* CTL_STATIC_ASSERT */

typedef volatile uint32_t reg32_t;

/* Where a register block is. A host unit test of a driver defines STM32F4_TEST_REGS and
 * provides stm32f4_test_map(), which returns RAM standing in for the block at that address
 * (tests/c/test_bxcan_driver.c); the firmware never defines it. */
#ifdef STM32F4_TEST_REGS
void *stm32f4_test_map(uintptr_t address);
#define STM32F4_ADDR(type, address) ((type *)stm32f4_test_map(address))
#else
#define STM32F4_ADDR(type, address) ((type *)(address))
#endif

/* ---- RCC (RM0090 section 7.3) ---- */
typedef struct {
    reg32_t CR, PLLCFGR, CFGR, CIR, AHB1RSTR, AHB2RSTR, AHB3RSTR, rsv0;
    reg32_t APB1RSTR, APB2RSTR, rsv1[2], AHB1ENR, AHB2ENR, AHB3ENR, rsv2;
    reg32_t APB1ENR, APB2ENR, rsv3[2], AHB1LPENR, AHB2LPENR, AHB3LPENR, rsv4;
    reg32_t APB1LPENR, APB2LPENR, rsv5[2], BDCR, CSR;
} rcc_regs_t;
CTL_STATIC_ASSERT(offsetof(rcc_regs_t, APB1ENR) == 0x40U, rcc_apb1enr_offset);
CTL_STATIC_ASSERT(offsetof(rcc_regs_t, CSR) == 0x74U, rcc_csr_offset);
#define RCC STM32F4_ADDR(rcc_regs_t, 0x40023800U)
#define RCC_CR_HSION (1U << 0)
#define RCC_CR_HSIRDY (1U << 1)
#define RCC_CR_HSEON (1U << 16)
#define RCC_CR_HSERDY (1U << 17)
#define RCC_CR_PLLON (1U << 24)
#define RCC_CR_PLLRDY (1U << 25)
#define RCC_PLLCFGR_SRC_HSE (1U << 22)
#define RCC_CFGR_SW_MASK 0x3U
#define RCC_CFGR_SW_PLL 0x2U
#define RCC_CFGR_SWS_MASK (0x3U << 2)
#define RCC_CFGR_SWS_PLL (0x2U << 2)
#define RCC_CFGR_PPRE1_DIV4 (0x5U << 10)
#define RCC_CFGR_PPRE2_DIV2 (0x4U << 13)
#define RCC_AHB1ENR_GPIOA (1U << 0)
#define RCC_AHB1ENR_GPIOB (1U << 1)
#define RCC_AHB2ENR_RNG (1U << 6)
#define RCC_APB1ENR_TIM5 (1U << 3)
#define RCC_APB1ENR_CAN1 (1U << 25)
#define RCC_APB1ENR_PWR (1U << 28)
#define RCC_APB2ENR_USART1 (1U << 4)
#define RCC_CSR_RMVF (1U << 24)
#define RCC_CSR_PINRSTF (1U << 26)
#define RCC_CSR_PORRSTF (1U << 27)
#define RCC_CSR_SFTRSTF (1U << 28)
#define RCC_CSR_IWDGRSTF (1U << 29)

/* ---- FLASH interface and PWR ---- */
/* ---- RNG (RM0090 section 24.4): clocked from the PLL's 48 MHz output (clock.c) ---- */
typedef struct {
    reg32_t CR, SR, DR;
} rng_regs_t;
#define RNG STM32F4_ADDR(rng_regs_t, 0x50060800U)
#define RNG_CR_RNGEN (1U << 2)
#define RNG_SR_DRDY (1U << 0)
#define RNG_SR_CECS (1U << 1)
#define RNG_SR_SECS (1U << 2)

#define FLASH_ACR (*STM32F4_ADDR(reg32_t, 0x40023C00U))
#define FLASH_ACR_LATENCY_5WS 5U
#define FLASH_ACR_PRFTEN (1U << 8)
#define FLASH_ACR_ICEN (1U << 9)
#define FLASH_ACR_DCEN (1U << 10)
#define PWR_CR (*STM32F4_ADDR(reg32_t, 0x40007000U))
#define PWR_CR_VOS (1U << 14) /* regulator scale 1: needed above 144 MHz */

/* ---- GPIO (section 8.4) ---- */
typedef struct {
    reg32_t MODER, OTYPER, OSPEEDR, PUPDR, IDR, ODR, BSRR, LCKR, AFR[2];
} gpio_regs_t;
CTL_STATIC_ASSERT(offsetof(gpio_regs_t, AFR) == 0x20U, gpio_afr_offset);
#define GPIOA STM32F4_ADDR(gpio_regs_t, 0x40020000U)
#define GPIOB STM32F4_ADDR(gpio_regs_t, 0x40020400U)

/* ---- USART (section 30.6) ---- */
typedef struct {
    reg32_t SR, DR, BRR, CR1, CR2, CR3, GTPR;
} usart_regs_t;
#define USART1 STM32F4_ADDR(usart_regs_t, 0x40011000U)
#define USART_SR_TXE (1U << 7)
#define USART_CR1_TE (1U << 3)
#define USART_CR1_UE (1U << 13)

/* ---- General-purpose timer TIM5 (section 18.4; same layout as TIM2..TIM4) ---- */
typedef struct {
    reg32_t CR1, CR2, SMCR, DIER, SR, EGR, CCMR1, CCMR2, CCER, CNT, PSC, ARR;
} tim_regs_t;
CTL_STATIC_ASSERT(offsetof(tim_regs_t, ARR) == 0x2CU, tim_arr_offset);
#define TIM5 STM32F4_ADDR(tim_regs_t, 0x40000C00U)
#define TIM_CR1_CEN (1U << 0)
#define TIM_EGR_UG (1U << 0)

/* ---- Independent watchdog (section 21.4) ---- */
typedef struct {
    reg32_t KR, PR, RLR, SR;
} iwdg_regs_t;
#define IWDG STM32F4_ADDR(iwdg_regs_t, 0x40003000U)
#define IWDG_KEY_FEED 0xAAAAU
#define IWDG_KEY_UNLOCK 0x5555U
#define IWDG_KEY_START 0xCCCCU
#define IWDG_SR_PVU (1U << 0)
#define IWDG_SR_RVU (1U << 1)

/* ---- bxCAN (section 32.9) ---- */
typedef struct {
    reg32_t IR, DTR, DLR, DHR; /* TIxR/TDTxR/TDLxR/TDHxR or RIxR/RDTxR/RDLxR/RDHxR */
} can_mailbox_t;
typedef struct {
    reg32_t FR1, FR2;
} can_filter_bank_t;
typedef struct {
    reg32_t MCR, MSR, TSR, RF0R, RF1R, IER, ESR, BTR;
    reg32_t rsv0[88];
    can_mailbox_t TX[3];
    can_mailbox_t RX[2];
    reg32_t rsv1[12];
    reg32_t FMR, FM1R, rsv2, FS1R, rsv3, FFA1R, rsv4, FA1R;
    reg32_t rsv5[8];
    can_filter_bank_t FB[28];
} can_regs_t;
CTL_STATIC_ASSERT(offsetof(can_regs_t, TX) == 0x180U, can_tx_offset);
CTL_STATIC_ASSERT(offsetof(can_regs_t, RX) == 0x1B0U, can_rx_offset);
CTL_STATIC_ASSERT(offsetof(can_regs_t, FMR) == 0x200U, can_fmr_offset);
CTL_STATIC_ASSERT(offsetof(can_regs_t, FA1R) == 0x21CU, can_fa1r_offset);
CTL_STATIC_ASSERT(offsetof(can_regs_t, FB) == 0x240U, can_fb_offset);
#define CAN1 STM32F4_ADDR(can_regs_t, 0x40006400U)
#define CAN_MCR_INRQ (1U << 0)
#define CAN_MCR_SLEEP (1U << 1)
#define CAN_MCR_TXFP (1U << 2)
#define CAN_MCR_ABOM (1U << 6)
#define CAN_MCR_RESET (1U << 15)
#define CAN_MSR_INAK (1U << 0)
#define CAN_MSR_SLAK (1U << 1)
#define CAN_MSR_ERRI (1U << 2)
#define CAN_TSR_RQCP0 (1U << 0)
#define CAN_TSR_TERR0 (1U << 3)
#define CAN_TSR_TME0 (1U << 26)
#define CAN_RF0R_FMP0 0x3U
#define CAN_RF0R_FOVR0 (1U << 4)
#define CAN_RF0R_RFOM0 (1U << 5)
#define CAN_IER_FMPIE0 (1U << 1)
#define CAN_IER_FOVIE0 (1U << 3)
#define CAN_IER_EWGIE (1U << 8)
#define CAN_IER_EPVIE (1U << 9)
#define CAN_IER_BOFIE (1U << 10)
#define CAN_IER_LECIE (1U << 11)
#define CAN_IER_ERRIE (1U << 15)
#define CAN_ESR_BOFF (1U << 2)
#define CAN_ESR_LEC_SHIFT 4U
#define CAN_ESR_LEC_MASK (0x7U << 4)
#define CAN_TIR_TXRQ (1U << 0)
#define CAN_RIR_RTR (1U << 1)
#define CAN_RIR_IDE (1U << 2)
#define CAN_ID_STD_SHIFT 21U
#define CAN_FMR_FINIT (1U << 0)

/* ---- Interrupt numbers (device vectors, table 61) ---- */
#define IRQ_CAN1_RX0 20U
#define IRQ_CAN1_SCE 22U

/* ---- Cortex-M4 NVIC ---- */
#define NVIC_ISER STM32F4_ADDR(reg32_t, 0xE000E100U)
#define NVIC_ICER STM32F4_ADDR(reg32_t, 0xE000E180U)
#define NVIC_IPR STM32F4_ADDR(volatile uint8_t, 0xE000E400U)

/** Enable a device interrupt at a priority (0 highest; the top 4 bits are implemented). */
static inline void nvic_enable(uint32_t irq, uint8_t priority)
{
    NVIC_IPR[irq] = (uint8_t)(priority << 4U);
    NVIC_ISER[irq >> 5U] = 1U << (irq & 31U);
}

/** Disable a device interrupt. */
static inline void nvic_disable(uint32_t irq)
{
    NVIC_ICER[irq >> 5U] = 1U << (irq & 31U);
}

/* ---- Cortex-M4 SysTick and system control block ---- */
typedef struct {
    reg32_t CTRL, LOAD, VAL, CALIB;
} systick_regs_t;
#define SYSTICK STM32F4_ADDR(systick_regs_t, 0xE000E010U)
#define SYSTICK_CTRL_ENABLE (1U << 0)
#define SYSTICK_CTRL_TICKINT (1U << 1)
#define SYSTICK_CTRL_CLKSOURCE (1U << 2) /* 1: the core clock (HCLK) */
#define SYSTICK_CTRL_COUNTFLAG (1U << 16)
#define SYSTICK_LOAD_MAX 0xFFFFFFU
#define SCB_ICSR (*STM32F4_ADDR(reg32_t, 0xE000ED04U))
#define SCB_ICSR_PENDSTCLR (1U << 25)
#define SCB_SHPR3 (*STM32F4_ADDR(reg32_t, 0xE000ED20U)) /* bits 31:24: SysTick priority */

/* ---- Debug MCU: freeze the watchdog while a debugger halts the core ---- */
#define DBGMCU_APB1_FZ (*STM32F4_ADDR(reg32_t, 0xE0042008U))
#define DBGMCU_APB1_FZ_IWDG_STOP (1U << 12)

#endif /* STM32F4_H */
