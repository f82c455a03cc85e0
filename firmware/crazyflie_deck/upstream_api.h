/* The part of the crazyflie-firmware API this app uses, declared with the prototypes of the
 * upstream headers named below (bitcraze/crazyflie-firmware; FreeRTOS-Kernel V10.4+ as its
 * vendor/FreeRTOS; the STM32F4 StdPeriph library in src/lib). Used only when
 * UWBLOC_UPSTREAM_STUBS is defined: CI compiles every C file of the app against it to catch
 * mistakes without a firmware checkout. Nothing here is linked or run. Macros keep the upstream
 * names and argument shapes; where upstream expands to port-specific code (a PendSV write, a
 * linker section) the stand-in only has to type-check the same arguments. */
#ifndef UWBLOC_UPSTREAM_API_H
#define UWBLOC_UPSTREAM_API_H

#ifndef UWBLOC_UPSTREAM_STUBS
#error "upstream_api.h stands in for the crazyflie-firmware headers only in the stub check"
#endif

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

/* --- FreeRTOS (portmacro.h of ARM_CM4F, projdefs.h, task.h) */
typedef long BaseType_t;
typedef unsigned long UBaseType_t;
typedef uint32_t TickType_t;
typedef struct tskTaskControlBlock *TaskHandle_t;
#define pdFALSE ((BaseType_t)0)
#define pdTRUE ((BaseType_t)1)
#define tskDEFAULT_INDEX_TO_NOTIFY (0)
TickType_t xTaskGetTickCount(void);
void vTaskDelay(const TickType_t xTicksToDelay);
TaskHandle_t xTaskGetCurrentTaskHandle(void);
uint32_t ulTaskGenericNotifyTake(UBaseType_t uxIndexToWaitOn, BaseType_t xClearCountOnExit,
				 TickType_t xTicksToWait);
void vTaskGenericNotifyGiveFromISR(TaskHandle_t xTaskToNotify, UBaseType_t uxIndexToNotify,
				   BaseType_t *pxHigherPriorityTaskWoken);
#define ulTaskNotifyTake(xClearCountOnExit, xTicksToWait)                                        \
	ulTaskGenericNotifyTake((tskDEFAULT_INDEX_TO_NOTIFY), (xClearCountOnExit), (xTicksToWait))
#define vTaskNotifyGiveFromISR(xTaskToNotify, pxHigherPriorityTaskWoken)                         \
	vTaskGenericNotifyGiveFromISR((xTaskToNotify), (tskDEFAULT_INDEX_TO_NOTIFY),             \
				      (pxHigherPriorityTaskWoken))
#define portYIELD_FROM_ISR(x) ((void)(x))

/* --- src/config/config.h (1 kHz tick) */
#define M2T(X) ((unsigned int)(X))
#define T2M(X) ((unsigned int)(X))

/* --- src/modules/interface/app.h (declared without a prototype upstream) */
void appMain();

/* --- src/modules/interface/app_channel.h */
#define APPCHANNEL_WAIT_FOREVER (-1)
#define APPCHANNEL_MTU (30)
int appchannelSendDataPacket(void *data, size_t length);
size_t appchannelReceiveDataPacket(void *buffer, size_t max_length, int timeout_ms);

/* --- src/utils/interface/configblock.h */
uint64_t configblockGetRadioAddress(void);

/* --- src/hal/interface/usec_time.h */
uint64_t usecTimestamp(void);

/* --- src/utils/interface/debug.h, console.h, eprintf.h (default: print on the console) */
typedef int (*putc_t)(int c);
int eprintf(putc_t putcf, const char *fmt, ...);
int consolePutchar(int ch);
#define DEBUG_PRINT(...) eprintf(consolePutchar, __VA_ARGS__)

/* --- src/deck/interface/deck_constants.h, deck_digital.h */
#define LOW 0x0
#define HIGH 0x1
#define INPUT 0x0
#define OUTPUT 0x1
typedef struct {
	uint8_t id;
} deckPin_t;
extern const deckPin_t DECK_GPIO_RX1;
extern const deckPin_t DECK_GPIO_TX1;
extern const deckPin_t DECK_GPIO_IO1;
void pinMode(const deckPin_t pin, const uint32_t mode);
void digitalWrite(const deckPin_t pin, const uint32_t val);
int digitalRead(const deckPin_t pin);

/* --- src/deck/interface/deck_spi.h (prescalers of stm32f4xx_spi.h, 84 MHz APB2) */
#define SPI_BAUDRATE_21MHZ ((uint16_t)0x0008)
#define SPI_BAUDRATE_12MHZ ((uint16_t)0x0010)
#define SPI_BAUDRATE_6MHZ ((uint16_t)0x0018)
#define SPI_BAUDRATE_3MHZ ((uint16_t)0x0020)
#define SPI_BAUDRATE_2MHZ ((uint16_t)0x0028)
void spiBegin(void);
void spiBeginTransaction(uint16_t baudRatePrescaler);
void spiEndTransaction();
bool spiExchange(size_t length, const uint8_t *data_tx, uint8_t *data_rx);

/* --- src/modules/interface/estimator/estimator.h */
typedef enum {
	StateEstimatorTypeAutoSelect = 0,
	StateEstimatorTypeComplementary,
	StateEstimatorType_COUNT,
} StateEstimatorType;

/* --- src/deck/interface/deck_core.h */
#define DECK_USING_PC11 (1 << 0)
#define DECK_USING_PC10 (1 << 1)
#define DECK_USING_IO_1 (1 << 4)
#define DECK_USING_PA5 (1 << 10)
#define DECK_USING_PA6 (1 << 11)
#define DECK_USING_PA7 (1 << 12)
#define DECK_USING_SPI (DECK_USING_PA5 | DECK_USING_PA6 | DECK_USING_PA7)
struct deckInfo_s;
typedef struct deckInfo_s DeckInfo;
struct deckMemDef_s;
typedef struct deck_driver {
	uint8_t vid;
	uint8_t pid;
	char *name;
	uint32_t usedPeriph;
	uint32_t usedGpio;
	StateEstimatorType requiredEstimator;
	bool requiredLowInterferenceRadioMode;
	bool requiredKalmanEstimatorAttitudeReversionOff;
	const struct deckMemDef_s *memoryDef;
	const struct deckMemDef_s *memoryDefSecondary;
	void (*init)(struct deckInfo_s *);
	bool (*test)(void);
	uint8_t (*status)(void);
} DeckDriver;
#define DECK_DRIVER(NAME)                                                                        \
	const struct deck_driver *driver_##NAME __attribute__((section(".deckDriver." #NAME), used)) = \
		&(NAME)

/* --- src/modules/interface/log.h */
typedef uint16_t logVarId_t;
logVarId_t logGetVarId(const char *group, const char *name);
float logGetFloat(logVarId_t varid);
static inline bool logVarIdIsValid(logVarId_t varId)
{
	return varId != 0xffffu;
}
struct log_s {
	uint8_t type;
	char *name;
	void *address;
};
#define LOG_UINT8 1
#define LOG_UINT16 2
#define LOG_UINT32 3
#define LOG_INT32 6
#define LOG_FLOAT 7
#define LOG_GROUP 0x80
#define LOG_START 1
#define LOG_STOP 0
#define LOG_ADD(TYPE, NAME, ADDRESS) {.type = TYPE, .name = #NAME, .address = (void *)(ADDRESS)},
#define LOG_GROUP_START(NAME)                                                                    \
	static const struct log_s __logs_##NAME[] __attribute__((section(".log." #NAME), used)) = { \
		LOG_ADD(LOG_GROUP | LOG_START, NAME, 0x0)
#define LOG_GROUP_STOP(NAME) LOG_ADD(LOG_GROUP | LOG_STOP, stop_##NAME, 0x0)};

/* --- src/modules/interface/param.h */
struct param_s {
	uint8_t type;
	uint8_t extended_type;
	char *name;
	void *address;
	void (*callback)(void);
	void *(*getter)(void);
};
#define PARAM_2BYTES 0x01
#define PARAM_TYPE_INT (0x00 << 2)
#define PARAM_UNSIGNED (0x01 << 3)
#define PARAM_GROUP (0x01 << 7)
#define PARAM_RONLY (1 << 6)
#define PARAM_START 1
#define PARAM_STOP 0
#define PARAM_UINT8 (0x00 | PARAM_TYPE_INT | PARAM_UNSIGNED)
#define PARAM_UINT16 (PARAM_2BYTES | PARAM_TYPE_INT | PARAM_UNSIGNED)
#define PARAM_ADD_FULL(TYPE, NAME, ADDRESS, CALLBACK, DEFAULT_GETTER)                            \
	{.type = (uint8_t)(TYPE), .extended_type = 0, .name = #NAME, .address = (void *)(ADDRESS),  \
	 .callback = (void (*)(void))CALLBACK, .getter = (void *(*)(void))DEFAULT_GETTER},
#define PARAM_ADD(TYPE, NAME, ADDRESS) PARAM_ADD_FULL(TYPE, NAME, ADDRESS, 0, 0)
#define PARAM_ADD_WITH_CALLBACK(TYPE, NAME, ADDRESS, CALLBACK)                                   \
	PARAM_ADD_FULL(TYPE, NAME, ADDRESS, CALLBACK, 0)
#define PARAM_GROUP_START(NAME)                                                                  \
	static struct param_s __params_##NAME[] __attribute__((section(".param." #NAME), used)) = { \
		PARAM_ADD_FULL(PARAM_GROUP | PARAM_START, NAME, 0x0, 0, 0)
#define PARAM_GROUP_STOP(NAME) PARAM_ADD_FULL(PARAM_GROUP | PARAM_STOP, stop_##NAME, 0x0, 0, 0)};

/* --- STM32F4xx StdPeriph (stm32f4xx.h, stm32f4xx_exti.h, stm32f4xx_syscfg.h) */
typedef enum { DISABLE = 0, ENABLE = !DISABLE } FunctionalState;
typedef enum { EXTI_Mode_Interrupt = 0x00, EXTI_Mode_Event = 0x04 } EXTIMode_TypeDef;
typedef enum {
	EXTI_Trigger_Rising = 0x08,
	EXTI_Trigger_Falling = 0x0C,
	EXTI_Trigger_Rising_Falling = 0x10
} EXTITrigger_TypeDef;
typedef struct {
	uint32_t EXTI_Line;
	EXTIMode_TypeDef EXTI_Mode;
	EXTITrigger_TypeDef EXTI_Trigger;
	FunctionalState EXTI_LineCmd;
} EXTI_InitTypeDef;
#define EXTI_Line11 ((uint32_t)0x00800)
#define EXTI_PortSourceGPIOC ((uint8_t)0x02)
#define EXTI_PinSource11 ((uint8_t)0x0B)
void EXTI_Init(EXTI_InitTypeDef *EXTI_InitStruct);
void SYSCFG_EXTILineConfig(uint8_t EXTI_PortSourceGPIOx, uint8_t EXTI_PinSourcex);

/* --- src/drivers/interface/exti.h */
void EXTI11_Callback(void);

#endif
