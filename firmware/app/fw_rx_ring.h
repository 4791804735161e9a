/*
 * fw_rx_ring.h - single-producer single-consumer lock-free ring of CAN frames.
 *
 * The producer is the CAN RX ISR (fw_isr_can_rx), the consumer the tick ISR. Each index is
 * written by one side only and published with release/acquire ordering, so neither side
 * ever masks interrupts. A push into a full ring drops the frame and counts it.
 */
#ifndef FW_RX_RING_H
#define FW_RX_RING_H

#include <stdatomic.h>
#include <stdbool.h>
#include <stdint.h>

#include "hal_can.h"

#define FW_RX_RING_SIZE 32u /* power of two; ~3.7 ms of a saturated 1 Mbit/s bus */

typedef struct fw_rx_ring {
    hal_can_frame slot[FW_RX_RING_SIZE];
    atomic_uint head;      /* next slot to write; producer only */
    atomic_uint tail;      /* next slot to read; consumer only */
    atomic_uint overflows; /* frames dropped because the ring was full; producer only */
} fw_rx_ring;

/* Empty the ring and zero the counter. Thread only, while neither side runs. */
void fw_rx_ring_init(fw_rx_ring *ring);

/* Producer: copy one frame in. false (and overflows + 1) when full. ISR-safe. */
bool fw_rx_ring_push(fw_rx_ring *ring, const hal_can_frame *frame);

/* Consumer: copy the oldest frame out. false when empty. ISR-safe. */
bool fw_rx_ring_pop(fw_rx_ring *ring, hal_can_frame *out);

/* Frames dropped so far. Any context. */
uint32_t fw_rx_ring_overflows(fw_rx_ring *ring);

#endif /* FW_RX_RING_H */
