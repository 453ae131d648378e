#include "airtime.h"

#include <cmath>

namespace uwbsim::airtime {

double frame_airtime_s(int preamble_symbols, int data_kbps, int bytes) {
  // DW1000 user manual (PHY): preamble symbols of 1017.63 ns at PRF 64 MHz; the SFD is 8 symbols at
  // 850 kbps and 6.8 Mbps, 64 at 110 kbps; the 21-bit PHR goes at 850 kbps (110 kbps in that mode); the
  // data carries 48 Reed-Solomon parity bits per 330 data bits at 1025.64 ns / 128.21 ns per bit.
  const double preamble_sym_s = 1017.63e-9;
  const int sfd_symbols = data_kbps == 110 ? 64 : 8;
  const double phr_bit_s = data_kbps == 110 ? 8205.13e-9 : 1025.64e-9;
  const double data_bit_s = data_kbps == 110 ? 8205.13e-9 : data_kbps == 850 ? 1025.64e-9 : 128.21e-9;
  const int data_bits = 8 * bytes;
  const int parity_bits = 48 * ((data_bits + 329) / 330);
  return (preamble_symbols + sfd_symbols) * preamble_sym_s + 21 * phr_bit_s + (data_bits + parity_bits) * data_bit_s;
}

}  // namespace uwbsim::airtime
