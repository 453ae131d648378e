#include "log_csv.h"

#include <cerrno>
#include <cstring>

#include "uwbsim/error.h"

namespace uwbsim {

std::string CsvLog::params_path(const std::string& log_path) {
  std::string stem = log_path;
  if (stem.size() > 4 && stem.compare(stem.size() - 4, 4, ".csv") == 0) stem.resize(stem.size() - 4);
  return stem + ".params.xml";
}

CsvLog::CsvLog(const std::string& path, const Params& p) : path_(path), tmp_(path + ".tmp") {
  f_ = std::fopen(tmp_.c_str(), "w");
  if (!f_) throw InputError(path, "--log", std::string("cannot write the log: ") + std::strerror(errno), "a writable path");
  std::fprintf(f_, "# uwbsim log: seed=%llu agents=%d scheme=%s coverage=%s ranging_hz=%g; preferences in %s\n",
               static_cast<unsigned long long>(p.seed), p.agents, p.resolved_scheme.c_str(), p.coverage.c_str(),
               p.ranging_hz, params_path(path).c_str());
  std::fprintf(f_,
               "t_s,id,true_x_m,true_y_m,est_x_m,est_y_m,sp_x_m,sp_y_m,pxx_m2,pxy_m2,pyy_m2,est_vx_mps,est_vy_mps,"
               "bias_x_mps2,bias_y_mps2,in_zone\n");
}

CsvLog::~CsvLog() {
  if (f_) {  // not closed: the run failed, leave nothing behind
    std::fclose(f_);
    std::remove(tmp_.c_str());
  }
}

void CsvLog::write(const std::vector<LogRow>& rows, double sim_hz) {
  for (const LogRow& r : rows)
    std::fprintf(f_, "%.6f,%d,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%d\n",
                 static_cast<double>(r.tick) / sim_hz, r.id, r.true_x, r.true_y, r.est_x, r.est_y, r.sp_x, r.sp_y, r.pxx,
                 r.pxy, r.pyy, r.est_vx, r.est_vy, r.bias_x, r.bias_y, r.in_zone);
}

void CsvLog::close() {
  std::fclose(f_);
  f_ = nullptr;
  if (std::rename(tmp_.c_str(), path_.c_str()) != 0)
    throw InputError(path_, "--log", std::string("cannot finish the log: ") + std::strerror(errno), "a writable path");
}

}  // namespace uwbsim
