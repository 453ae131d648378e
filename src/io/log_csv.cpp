#include "log_csv.h"

namespace uwbsim {

std::string CsvLog::params_path(const std::string& log_path) {
  std::string stem = log_path;
  if (stem.size() > 4 && stem.compare(stem.size() - 4, 4, ".csv") == 0) stem.resize(stem.size() - 4);
  return stem + ".params.xml";
}

CsvLog::CsvLog(const std::string& path, const Params& p) : own_(std::make_unique<CheckedFile>(path)), f_(own_.get()) {
  header(path, p);
}

CsvLog::CsvLog(CheckedFile& file, const Params& p) : f_(&file) { header(file.path(), p); }

void CsvLog::header(const std::string& path, const Params& p) {
  f_->printf("# uwbsim log: seed=%llu agents=%d scheme=%s coverage=%s ranging_hz=%g; preferences in %s\n",
             static_cast<unsigned long long>(p.seed), p.agents, p.scheme.c_str(), p.coverage.c_str(),
             p.ranging_hz, params_path(path).c_str());
  f_->printf(
      "t_s,id,true_x_m,true_y_m,est_x_m,est_y_m,sp_x_m,sp_y_m,pxx_m2,pxy_m2,pyy_m2,est_vx_mps,est_vy_mps,"
      "bias_x_mps2,bias_y_mps2,in_zone\n");
}

void CsvLog::write(const std::vector<SampleView>& rows, double sim_hz) {
  for (const SampleView& r : rows) {
    if (f_->failed()) return;  // the first error is kept; close() reports it
    f_->printf("%.6f,%d,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%d\n",
               static_cast<double>(r.tick) / sim_hz, r.id, r.true_x_m, r.true_y_m, r.est_x_m, r.est_y_m, r.sp_x_m,
               r.sp_y_m, r.pxx, r.pxy, r.pyy, r.est_vx_mps, r.est_vy_mps, r.bias_x_mps2, r.bias_y_mps2, r.in_zone);
  }
}

void CsvLog::close() {
  if (own_) own_->finish();
}

}  // namespace uwbsim
