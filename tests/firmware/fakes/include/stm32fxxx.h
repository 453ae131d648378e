/* Host fake of the STM32 StdPeriph EXTI/SYSCFG subset a deck driver uses. */
#ifndef FAKE_STM32FXXX_H
#define FAKE_STM32FXXX_H
#include <stdint.h>
#ifdef __cplusplus
extern "C" {
#endif
typedef enum { DISABLE = 0, ENABLE = !DISABLE } FunctionalState;
typedef enum { EXTI_Mode_Interrupt = 0x00, EXTI_Mode_Event = 0x04 } EXTIMode_TypeDef;
typedef enum { EXTI_Trigger_Rising = 0x08, EXTI_Trigger_Falling = 0x0C, EXTI_Trigger_Rising_Falling = 0x10 } EXTITrigger_TypeDef;
typedef struct {
  uint32_t EXTI_Line;
  EXTIMode_TypeDef EXTI_Mode;
  EXTITrigger_TypeDef EXTI_Trigger;
  FunctionalState EXTI_LineCmd;
} EXTI_InitTypeDef;
#define EXTI_Line5 ((uint32_t)0x00020)
#define EXTI_Line11 ((uint32_t)0x00800)
#define EXTI_Line12 ((uint32_t)0x01000)
#define EXTI_PortSourceGPIOA ((uint8_t)0x00)
#define EXTI_PortSourceGPIOB ((uint8_t)0x01)
#define EXTI_PortSourceGPIOC ((uint8_t)0x02)
#define EXTI_PinSource5 ((uint8_t)0x05)
#define EXTI_PinSource11 ((uint8_t)0x0B)
#define EXTI_PinSource12 ((uint8_t)0x0C)
void EXTI_Init(EXTI_InitTypeDef *init);
void SYSCFG_EXTILineConfig(uint8_t portSource, uint8_t pinSource);
#ifdef __cplusplus
}
#endif
#endif
