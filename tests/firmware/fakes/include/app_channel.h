/* Stand-in for crazyflie-firmware's src/modules/interface/app_channel.h (the
 * names and signatures deck B uses): CRTP port 13 channel 2 packets of up to
 * APPCHANNEL_MTU bytes. The host fake is a queue the tests fill
 * (fake_platform.hpp: Platform::appchannel_rx / appchannel_tx). */
#pragma once

#include <stdbool.h>
#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#define APPCHANNEL_WAIT_FOREVER (-1)
#define APPCHANNEL_MTU (30)

size_t appchannelReceiveDataPacket(void *buffer, size_t max_length, int timeout_ms);
int appchannelSendDataPacket(void *data, size_t length);

#ifdef __cplusplus
}
#endif
