/* Host stand-in for the generated autoconf.h of the cf2 image (firmware/app-config
 * merged into upstream's defconfig): the options that kalman_core and its
 * measurement models read. Everything else keeps upstream's Kconfig default
 * (the new TDoA outlier filter, i.e. CONFIG_ESTIMATOR_KALMAN_TDOA_OUTLIERFILTER_FALLBACK
 * not set; the initial yaw std 10 mrad). */
#ifndef UWBSIM_CF_HOST_AUTOCONF_H
#define UWBSIM_CF_HOST_AUTOCONF_H
#define CONFIG_PLATFORM_CF2 1
#define CONFIG_ESTIMATOR_KALMAN_ENABLE 1
#define CONFIG_ESTIMATOR_KALMAN_INITIAL_YAW_STD 10
#define CONFIG_DECK_LOCO 1
#define CONFIG_DECK_LOCO_ALGORITHM_TDOA3 1
#define CONFIG_DECK_FLOW 1
#endif
