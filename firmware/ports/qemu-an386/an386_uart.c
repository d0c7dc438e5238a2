/* an386_uart.c - CMSDK APB UART0 driver (see an386_uart.h).
 *
 * QEMU's model transmits a byte synchronously when DATA is written and raises the TX
 * interrupt when the holding register empties; the RX side holds one byte and applies
 * back-pressure to the host socket while it is full. The driver is written for the
 * real CMSDK UART and does not rely on either property. */
#include "an386_uart.h"

#include "an386_regs.h"

#define RING_SIZE 4096u /* power of two */
#define RING_MASK (RING_SIZE - 1u)

typedef struct ring {
    volatile uint32_t head; /* written by the producer only */
    volatile uint32_t tail; /* written by the consumer only */
    uint8_t buf[RING_SIZE];
} ring;

static ring g_rx, g_tx;
static volatile uint32_t g_tx_busy; /* a byte is in the transmit holding register */
static an386_uart_stats g_stats;

static uint32_t ring_used(const ring *r) { return r->head - r->tail; }

void an386_uart_init(void)
{
    const uint32_t b = AN386_UART0_BASE;
    UART_CTRL(b) = 0;
    UART_BAUDDIV(b) = 16u; /* the minimum divider: 1.5625 Mbaud at 25 MHz */
    /* The bootloader jumps here without a reset, so the UART may still hold a byte it
     * received. With its RX flag cleared below, that byte would never interrupt, and a
     * full holding register takes no further byte: receive would be dead for good
     * (seen: now and then, after a start, the application answered no request while its
     * heartbeats went out). Drain it, and clear the overrun flags. */
    while ((UART_STATE(b) & UART_STATE_RXFULL) != 0u) {
        (void)UART_DATA(b);
    }
    UART_STATE(b) = UART_STATE_RXOVR | UART_STATE_TXOVR; /* write 1: clear */
    UART_INTSTATUS(b) = UART_INT_TX | UART_INT_RX | UART_INT_RXO;
    UART_CTRL(b) = UART_CTRL_TXEN | UART_CTRL_RXEN | UART_CTRL_TXIE | UART_CTRL_RXIE |
                   UART_CTRL_RXOIE;
    cm4_irq_enable(AN386_IRQ_UART0_RX, AN386_PRIO_UART);
    cm4_irq_enable(AN386_IRQ_UART0_TX, AN386_PRIO_UART);
    cm4_irq_enable(AN386_IRQ_UART_OVF, AN386_PRIO_UART);
}

/* Start the transmitter if it is idle and bytes are queued. */
static void tx_kick(void)
{
    uint32_t saved = cm4_irq_save();
    if (!g_tx_busy && ring_used(&g_tx) != 0u) {
        g_tx_busy = 1u;
        uint8_t c = g_tx.buf[g_tx.tail & RING_MASK];
        g_tx.tail = g_tx.tail + 1u;
        UART_DATA(AN386_UART0_BASE) = c;
        g_stats.tx_bytes++;
    }
    cm4_irq_restore(saved);
}

size_t an386_uart_write(const uint8_t *buf, size_t n)
{
    uint32_t room = RING_SIZE - ring_used(&g_tx);
    size_t k = n < room ? n : room;
    uint32_t head = g_tx.head;
    for (size_t i = 0; i < k; i++) {
        g_tx.buf[(head + (uint32_t)i) & RING_MASK] = buf[i];
    }
    __asm volatile("dmb" ::: "memory"); /* bytes before the index that publishes them */
    g_tx.head = head + (uint32_t)k;
    tx_kick();
    return k;
}

size_t an386_uart_read(uint8_t *buf, size_t cap)
{
    uint32_t avail = ring_used(&g_rx);
    size_t k = cap < avail ? cap : avail;
    uint32_t tail = g_rx.tail;
    for (size_t i = 0; i < k; i++) {
        buf[i] = g_rx.buf[(tail + (uint32_t)i) & RING_MASK];
    }
    __asm volatile("dmb" ::: "memory");
    g_rx.tail = tail + (uint32_t)k;
    return k;
}

void an386_uart_puts_blocking(const char *s)
{
    size_t n = 0;
    while (s[n] != '\0') {
        n++;
    }
    while (n > 0u) {
        size_t k = an386_uart_write((const uint8_t *)s, n);
        s += k;
        n -= k;
    }
    while (ring_used(&g_tx) != 0u || g_tx_busy) {
        cm4_nop();
    }
}

void an386_uart_get_stats(an386_uart_stats *s)
{
    uint32_t saved = cm4_irq_save();
    *s = g_stats;
    cm4_irq_restore(saved);
}

void UART0RX_IRQHandler(void);
void UART0RX_IRQHandler(void)
{
    const uint32_t b = AN386_UART0_BASE;
    UART_INTSTATUS(b) = UART_INT_RX;
    while ((UART_STATE(b) & UART_STATE_RXFULL) != 0u) {
        uint8_t c = (uint8_t)UART_DATA(b);
        if (ring_used(&g_rx) < RING_SIZE) {
            g_rx.buf[g_rx.head & RING_MASK] = c;
            __asm volatile("dmb" ::: "memory");
            g_rx.head = g_rx.head + 1u;
            g_stats.rx_bytes++;
        } else {
            g_stats.rx_ring_overflow++;
        }
    }
}

void UART0TX_IRQHandler(void);
void UART0TX_IRQHandler(void)
{
    const uint32_t b = AN386_UART0_BASE;
    UART_INTSTATUS(b) = UART_INT_TX;
    if (ring_used(&g_tx) != 0u) {
        uint8_t c = g_tx.buf[g_tx.tail & RING_MASK];
        g_tx.tail = g_tx.tail + 1u;
        UART_DATA(b) = c;
        g_stats.tx_bytes++;
    } else {
        g_tx_busy = 0u;
    }
}

/* RX overrun (UARTs 0..2 share IRQ 12): count and clear. */
void UARTOVF_IRQHandler(void);
void UARTOVF_IRQHandler(void)
{
    const uint32_t b = AN386_UART0_BASE;
    if ((UART_STATE(b) & UART_STATE_RXOVR) != 0u) {
        g_stats.rx_hw_overrun++;
    }
    UART_INTSTATUS(b) = UART_INT_RXO;
}
