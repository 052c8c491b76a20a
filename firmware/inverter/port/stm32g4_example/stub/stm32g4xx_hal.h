#ifndef BLDC_INV_STUB_STM32G4XX_HAL_H
#define BLDC_INV_STUB_STM32G4XX_HAL_H
/* A stand-in for the vendor's HAL header, declaring only what inverter_port.c uses, so the
 * example compiles in CI without vendor code. The names follow the STM32G4 HAL's; on a real
 * board, delete stub/ and build against the STM32CubeG4 HAL instead. */

#include <stdint.h>

typedef enum { HAL_OK = 0, HAL_ERROR = 1, HAL_BUSY = 2, HAL_TIMEOUT = 3 } HAL_StatusTypeDef;

typedef struct {
  uint32_t Identifier;
  uint32_t IdType;
  uint32_t TxFrameType;
  uint32_t DataLength;
  uint32_t ErrorStateIndicator;
  uint32_t BitRateSwitch;
  uint32_t FDFormat;
  uint32_t TxEventFifoControl;
  uint32_t MessageMarker;
} FDCAN_TxHeaderTypeDef;

typedef struct {
  uint32_t Identifier;
  uint32_t IdType;
  uint32_t RxFrameType;
  uint32_t DataLength;
  uint32_t ErrorStateIndicator;
  uint32_t BitRateSwitch;
  uint32_t FDFormat;
  uint32_t RxTimestamp;
  uint32_t FilterIndex;
  uint32_t IsFilterMatchingFrame;
} FDCAN_RxHeaderTypeDef;

typedef struct FDCAN_HandleTypeDef FDCAN_HandleTypeDef;
typedef struct TIM_HandleTypeDef TIM_HandleTypeDef;
typedef struct ADC_HandleTypeDef ADC_HandleTypeDef;

#define FDCAN_STANDARD_ID 0x00000000u
#define FDCAN_DATA_FRAME 0x00000000u
#define FDCAN_ESI_ACTIVE 0x00000000u
#define FDCAN_BRS_ON 0x00100000u
#define FDCAN_FD_CAN 0x00200000u
#define FDCAN_NO_TX_EVENTS 0x00000000u
#define FDCAN_RX_FIFO0 0x00000040u
/* DLC codes of FD lengths 8, 12, 16, 20, 24, 32, 48, 64 (the HAL's FDCAN_DLC_BYTES_* values). */
#define FDCAN_DLC_BYTES_8 0x8u
#define FDCAN_DLC_BYTES_16 0xAu
#define FDCAN_DLC_BYTES_32 0xDu

HAL_StatusTypeDef HAL_FDCAN_AddMessageToTxFifoQ(FDCAN_HandleTypeDef* h,
                                                const FDCAN_TxHeaderTypeDef* header,
                                                const uint8_t* data);
HAL_StatusTypeDef HAL_FDCAN_GetRxMessage(FDCAN_HandleTypeDef* h, uint32_t fifo,
                                         FDCAN_RxHeaderTypeDef* header, uint8_t* data);
uint32_t HAL_FDCAN_GetRxFifoFillLevel(const FDCAN_HandleTypeDef* h, uint32_t fifo);

/* Register access the port does directly (TIM1 compare, MOE; TIM2 counter; ADC injected). */
void board_tim1_set_compare(uint32_t ccr1, uint32_t ccr2, uint32_t ccr3);
void board_tim1_outputs(int enabled); /* BDTR.MOE: 0 opens every switch at once */
uint32_t board_tim1_period_counts(void);
uint32_t board_tim2_count_us(void); /* 32-bit free-running at 1 MHz */
uint32_t board_adc_injected(int rank); /* 12-bit result of an injected channel */
uint32_t board_tim3_encoder_count(void);

#endif
