// gaingen - WPILib-exact flywheel gains (Kalman, LQR, feedforward) as JSON and a C header.
// See tools/gaingen/README.md for flags, config keys, outputs and the fixed-point choice.
#include <cerrno>
#include <cinttypes>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

#include "gg_math.hpp"

namespace {

// ---------------------------------------------------------------- motor table

struct Motor {
    const char *name;
    double nominal_v, stall_torque_nm, stall_current_a, free_current_a, free_speed_rad_s;
};

const Motor k_motors[] = {
#define FW_MOTOR(name, v, tau, istall, ifree, wfree) {name, v, tau, istall, ifree, wfree},
#include "motors.def"
};

// No back-EMF (kV = 0) means no free speed; r_max is then capped here: just above the
// fastest free speed in the motor table (BanebotsRS550, 1989.7 rad/s).
constexpr double k_r_max_cap_rad_s = 2000.0;
// Fixed-point formats leave this factor of headroom above r_max and u_max.
constexpr double k_fixed_headroom = 4.0;
constexpr int k_max_frac = 30;
constexpr double k_pi = 3.14159265358979323846;

// ---------------------------------------------------------------- errors

struct BadInput {
    std::string msg;
};

[[noreturn]] void fail(const std::string &msg) {
    throw BadInput{msg};
}

std::string fmt_num(double v) {
    char buf[64];
    for (int prec = 15; prec <= 17; ++prec) {
        std::snprintf(buf, sizeof buf, "%.*g", prec, v);
        if (std::strtod(buf, nullptr) == v) {
            break;
        }
    }
    return buf;
}

// ---------------------------------------------------------------- raw inputs

struct KeyDef {
    const char *key;  // config key
    const char *flag; // command-line flag
};

const KeyDef k_keys[] = {
    {"kv", "--kv"},
    {"ka", "--ka"},
    {"motor", "--motor"},
    {"motor_count", "--motor-count"},
    {"moi", "--moi"},
    {"gearing", "--gearing"},
    {"dt", "--dt"},
    {"qelms", "--qelms"},
    {"relms", "--relms"},
    {"model_std", "--model-std"},
    {"meas_std", "--meas-std"},
    {"max_voltage", "--max-voltage"},
    {"input_delay", "--input-delay"},
    {"counts_per_rev", "--counts-per-rev"},
};

struct Raw {
    std::string value;
    std::string where; // how to name it in an error: "--ka" or "ka (file:3)"
};

using RawMap = std::map<std::string, Raw>;

const KeyDef *key_by_flag(const std::string &flag) {
    for (const KeyDef &k : k_keys) {
        if (flag == k.flag) {
            return &k;
        }
    }
    return nullptr;
}

const KeyDef *key_by_name(const std::string &key) {
    for (const KeyDef &k : k_keys) {
        if (key == k.key) {
            return &k;
        }
    }
    return nullptr;
}

std::string trim(const std::string &s) {
    size_t b = s.find_first_not_of(" \t\r\n");
    if (b == std::string::npos) {
        return "";
    }
    size_t e = s.find_last_not_of(" \t\r\n");
    return s.substr(b, e - b + 1);
}

void read_config(const std::string &path, RawMap *cfg) {
    std::ifstream in(path);
    if (!in) {
        fail("--config: cannot read '" + path + "': " + std::strerror(errno));
    }
    std::string line;
    int lineno = 0;
    while (std::getline(in, line)) {
        ++lineno;
        size_t hash = line.find('#');
        if (hash != std::string::npos) {
            line.erase(hash);
        }
        line = trim(line);
        if (line.empty()) {
            continue;
        }
        const std::string at = path + ":" + std::to_string(lineno);
        size_t eq = line.find('=');
        if (eq == std::string::npos) {
            fail("--config " + at + ": '" + line + "' is not 'key = value'");
        }
        std::string key = trim(line.substr(0, eq));
        std::string val = trim(line.substr(eq + 1));
        if (!key_by_name(key)) {
            std::string all;
            for (const KeyDef &k : k_keys) {
                all += std::string(all.empty() ? "" : ", ") + k.key;
            }
            fail("--config " + at + ": unknown key '" + key + "' (allowed: " + all + ")");
        }
        if (cfg->count(key)) {
            fail("--config " + at + ": " + key + " given twice");
        }
        (*cfg)[key] = Raw{val, key + " (" + at + ")"};
    }
}

// ---------------------------------------------------------------- typed inputs

struct Inputs {
    bool sysid = false;
    double kv = 0, ka = 0;
    int motor = -1, motor_count = 1;
    double moi = 0, gearing = 0;
    std::vector<double> dts;
    double qelms = 0, relms = 0, model_std = 0, meas_std = 0;
    double max_voltage = 12.0, input_delay = 0.0;
    long counts_per_rev = 2048;
};

double parse_double(const Raw &r) {
    const std::string s = trim(r.value);
    if (s.empty()) {
        fail(r.where + ": empty value (expected a finite number)");
    }
    char *end = nullptr;
    errno = 0;
    double v = std::strtod(s.c_str(), &end);
    if (*end != '\0') {
        fail(r.where + ": '" + s + "' is not a number");
    }
    if (!std::isfinite(v) || (errno == ERANGE && std::fabs(v) > 1.0)) {
        fail(r.where + ": '" + s + "' is not a finite number");
    }
    return v == 0.0 ? 0.0 : v; // no -0 in the echo or the hash
}

long parse_long(const Raw &r, long lo, long hi) {
    const std::string s = trim(r.value);
    char *end = nullptr;
    errno = 0;
    long v = std::strtol(s.c_str(), &end, 10);
    if (s.empty() || *end != '\0' || errno == ERANGE || v < lo || v > hi) {
        fail(r.where + ": '" + s + "' is out of range (allowed: integer " + std::to_string(lo) +
             " to " + std::to_string(hi) + ")");
    }
    return v;
}

enum class Range { Positive, NonNegative };

double get_double(const Raw &r, Range range, double hi, const char *unit) {
    double v = parse_double(r);
    bool ok = (range == Range::Positive) ? v > 0.0 : v >= 0.0;
    if (std::isfinite(hi) && v > hi) {
        ok = false;
    }
    if (!ok) {
        std::string allowed = range == Range::Positive ? "> 0" : ">= 0";
        if (std::isfinite(hi)) {
            allowed = (range == Range::Positive ? "0 < x <= " : "0 <= x <= ") + fmt_num(hi);
        }
        fail(r.where + ": " + fmt_num(v) + " is out of range (allowed: " + allowed + " " + unit +
             ")");
    }
    return v;
}

int find_motor(const Raw &r) {
    const std::string want = trim(r.value);
    for (size_t i = 0; i < sizeof k_motors / sizeof k_motors[0]; ++i) {
        if (strcasecmp(want.c_str(), k_motors[i].name) == 0) {
            return static_cast<int>(i);
        }
    }
    std::string all;
    for (const Motor &m : k_motors) {
        all += std::string(all.empty() ? "" : ", ") + m.name;
    }
    fail(r.where + ": unknown motor '" + want + "' (allowed: " + all + ")");
}

Inputs typed_inputs(const RawMap &m) {
    Inputs in;
    auto has = [&](const char *k) { return m.count(k) != 0; };
    auto req = [&](const char *k, const std::string &why) -> const Raw & {
        auto it = m.find(k);
        if (it == m.end()) {
            const KeyDef *kd = key_by_name(k);
            fail(std::string(kd->flag) + ": missing (" + why + ")");
        }
        return it->second;
    };
    const bool any_sysid = has("kv") || has("ka");
    const bool any_phys = has("motor") || has("motor_count") || has("moi") || has("gearing");
    if (any_sysid && any_phys) {
        const char *s = has("kv") ? "kv" : "ka";
        const char *p = has("motor")     ? "motor"
                        : has("moi")     ? "moi"
                        : has("gearing") ? "gearing"
                                         : "motor_count";
        fail(m.at(s).where + " conflicts with " + m.at(p).where +
             ": give either --kv/--ka (SysId model) or --motor/--motor-count/--moi/--gearing "
             "(physical model), not both");
    }
    if (!any_sysid && !any_phys) {
        fail("--kv/--ka or --motor/--moi/--gearing: missing (no plant model given)");
    }
    if (any_sysid) {
        in.sysid = true;
        in.kv = get_double(req("kv", "SysId model needs --kv and --ka; allowed: >= 0 V/(rad/s)"),
                           Range::NonNegative, INFINITY, "V/(rad/s)");
        in.ka = get_double(req("ka", "SysId model needs --kv and --ka; allowed: > 0 V/(rad/s^2)"),
                           Range::Positive, INFINITY, "V/(rad/s^2)");
    } else {
        in.motor = find_motor(req("motor", "physical model needs --motor, --moi and --gearing"));
        if (has("motor_count")) {
            in.motor_count = static_cast<int>(parse_long(m.at("motor_count"), 1, 64));
        }
        in.moi = get_double(req("moi", "physical model needs --moi; allowed: > 0 kg*m^2"),
                            Range::Positive, INFINITY, "kg*m^2");
        in.gearing =
            get_double(req("gearing", "physical model needs --gearing (output over input); "
                                      "allowed: > 0"),
                       Range::Positive, INFINITY, "");
    }
    {
        const Raw &r = req("dt", "control period(s) in s, comma-separated; allowed: 0 < dt <= 1");
        std::stringstream ss(r.value);
        std::string item;
        std::vector<long> hzs;
        while (std::getline(ss, item, ',')) {
            Raw one{item, r.where};
            double dt = get_double(one, Range::Positive, 1.0, "s");
            long hz = std::lround(1.0 / dt);
            for (size_t i = 0; i < hzs.size(); ++i) {
                if (hzs[i] == hz) {
                    fail(r.where + ": '" + trim(r.value) + "' names " + std::to_string(hz) +
                         " Hz twice (allowed: distinct rates, HZ = round(1/dt))");
                }
            }
            hzs.push_back(hz);
            in.dts.push_back(dt);
        }
        if (in.dts.empty() || r.value.find_last_not_of(" \t") == std::string::npos ||
            trim(r.value).back() == ',') {
            fail(r.where + ": '" + trim(r.value) +
                 "' is not a list of periods (allowed: 0 < dt <= 1 s, comma-separated)");
        }
    }
    in.qelms = get_double(req("qelms", "LQR state excursion; allowed: > 0 rad/s"), Range::Positive,
                          INFINITY, "rad/s");
    in.relms = get_double(req("relms", "LQR control effort; allowed: > 0 V"), Range::Positive,
                          INFINITY, "V");
    in.model_std = get_double(req("model_std", "Kalman model std dev; allowed: > 0 rad/s"),
                              Range::Positive, INFINITY, "rad/s");
    in.meas_std = get_double(req("meas_std", "Kalman measurement std dev; allowed: > 0 rad/s"),
                             Range::Positive, INFINITY, "rad/s");
    if (has("max_voltage")) {
        in.max_voltage = get_double(m.at("max_voltage"), Range::Positive, 30.0, "V");
    }
    if (has("input_delay")) {
        in.input_delay = get_double(m.at("input_delay"), Range::NonNegative, 1.0, "s");
    }
    if (has("counts_per_rev")) {
        in.counts_per_rev = parse_long(m.at("counts_per_rev"), 1, 1L << 24);
    }
    return in;
}

// Canonical input text: "key=value\n" in a fixed order, numbers in shortest round-trip form.
// FW_GAINS_HASH is FNV-1a 32 of exactly this text; the header banner shows it.
std::vector<std::pair<std::string, std::string>> canonical(const Inputs &in) {
    std::vector<std::pair<std::string, std::string>> kv;
    kv.push_back({"model", in.sysid ? "sysid" : "physical"});
    if (in.sysid) {
        kv.push_back({"kv", fmt_num(in.kv)});
        kv.push_back({"ka", fmt_num(in.ka)});
    } else {
        kv.push_back({"motor", k_motors[in.motor].name});
        kv.push_back({"motor_count", std::to_string(in.motor_count)});
        kv.push_back({"moi", fmt_num(in.moi)});
        kv.push_back({"gearing", fmt_num(in.gearing)});
    }
    std::string dts;
    for (double d : in.dts) {
        dts += (dts.empty() ? "" : ",") + fmt_num(d);
    }
    kv.push_back({"dt", dts});
    kv.push_back({"qelms", fmt_num(in.qelms)});
    kv.push_back({"relms", fmt_num(in.relms)});
    kv.push_back({"model_std", fmt_num(in.model_std)});
    kv.push_back({"meas_std", fmt_num(in.meas_std)});
    kv.push_back({"max_voltage", fmt_num(in.max_voltage)});
    kv.push_back({"input_delay", fmt_num(in.input_delay)});
    kv.push_back({"counts_per_rev", std::to_string(in.counts_per_rev)});
    return kv;
}

uint32_t fnv1a32(const std::string &s) {
    uint32_t h = 2166136261u;
    for (unsigned char c : s) {
        h ^= c;
        h *= 16777619u;
    }
    return h;
}

// ---------------------------------------------------------------- gains

struct QCoef {
    int32_t mul = 0;
    int shift = 0;
};

struct Rate {
    double dt = 0;
    long hz = 0;
    gg::Mat ad, bd, lqr_k, lqr_s, kalman_k, kalman_p, ff_r, ff_rprev;
    double enc_vel = 0;
    QCoef q_ad, q_bd, q_kalman_k, q_lqr_k, q_ff_r, q_ff_rprev, q_enc_vel;
};

struct Gains {
    gg::Mat a, b, c, d;
    double u_max = 0, r_max = 0;
    int vel_frac = 0, volt_frac = 0;
    int32_t q_u_max = 0, q_r_max = 0;
    std::vector<Rate> rates;
};

std::string model_flags(const Inputs &in) {
    return in.sysid ? "--kv/--ka" : "--motor/--motor-count/--moi/--gearing";
}

// The model inputs as given, for messages: "(kv 0, ka 1e+300)".
std::string model_values(const Inputs &in) {
    if (in.sysid) {
        return "(kv " + fmt_num(in.kv) + ", ka " + fmt_num(in.ka) + ")";
    }
    return "(motor " + std::string(k_motors[in.motor].name) + " x" +
           std::to_string(in.motor_count) + ", moi " + fmt_num(in.moi) + ", gearing " +
           fmt_num(in.gearing) + ")";
}

// Largest frac in [0, k_max_frac] with headroom * limit * 2^frac <= INT32_MAX.
int choose_frac(double limit, const std::string &what) {
    for (int f = k_max_frac; f >= 0; --f) {
        if (k_fixed_headroom * limit * std::ldexp(1.0, f) <= 2147483647.0) {
            return f;
        }
    }
    fail(what + ": " + fmt_num(limit) + " is too large for the fixed-point build (allowed: <= " +
         fmt_num(2147483647.0 / k_fixed_headroom) + ")");
}

// c = mul * 2^(in_frac - out_frac - shift): the largest shift in [0, 62] keeping
// |mul| <= 2^31 - 1, so no precision is wasted.
QCoef quantize(double c, int in_frac, int out_frac, const std::string &what) {
    QCoef q;
    if (c == 0.0) {
        return q;
    }
    for (int shift = 62; shift >= 0; --shift) {
        double scaled = std::ldexp(c, shift + out_frac - in_frac);
        double m = std::round(scaled); // half away from zero
        if (std::fabs(m) <= 2147483647.0) {
            q.mul = static_cast<int32_t>(m);
            q.shift = shift;
            double back = std::ldexp(static_cast<double>(q.mul), in_frac - out_frac - shift);
            // Demand at least float precision: 2^-24 relative.
            if (std::fabs(back - c) > std::ldexp(std::fabs(c), -24)) {
                fail(what + " = " + fmt_num(c) +
                     " cannot be represented in fixed point (needs shift > 62; allowed "
                     "|mul| <= 2^31-1, shift 0..62)");
            }
            return q;
        }
    }
    fail(what + " = " + fmt_num(c) +
         " is too large for fixed point (needs shift < 0; allowed |mul| <= 2^31-1, shift 0..62)");
}

// Names the inputs behind a DARE precondition failure. Q/R problems point at the cost or
// noise flag; (A, B) at the model; (A, C) detectability at both (Q too small for A's modes).
void dare_fail(gg::DareError e, const std::string &who, const std::string &flag_q,
               const std::string &flag_r, const std::string &flag_model) {
    using gg::DareError;
    std::string f;
    switch (e) {
    case DareError::QNotSymmetric:
    case DareError::QNotPositiveSemidefinite:
        f = flag_q;
        break;
    case DareError::RNotSymmetric:
    case DareError::RNotPositiveDefinite:
        f = flag_r;
        break;
    case DareError::ACNotDetectable:
        f = flag_q + " with " + flag_model;
        break;
    default:
        f = flag_model;
        break;
    }
    fail(f + ": " + who + ": " + gg::dare_error_text(e) +
         " (allowed: a model and costs whose DARE is well posed in double precision)");
}

Gains compute(const Inputs &in) {
    Gains g;
    double a, b;
    if (in.sysid) {
        a = -in.kv / in.ka;
        b = 1.0 / in.ka;
    } else {
        // WPILib DCMotor for a gearbox of N, then LinearSystemId::FlywheelSystem.
        const Motor &m = k_motors[in.motor];
        const double n = in.motor_count;
        const double stall_torque = m.stall_torque_nm * n;
        const double stall_current = m.stall_current_a * n;
        const double free_current = m.free_current_a * n;
        const double r = m.nominal_v / stall_current;
        const double kv = m.free_speed_rad_s / (m.nominal_v - r * free_current);
        const double kt = stall_torque / stall_current;
        a = -std::pow(in.gearing, 2) * kt / (kv * r * in.moi);
        b = in.gearing * kt / (r * in.moi);
    }
    if (!std::isfinite(a) || !std::isfinite(b) || b <= 0.0) {
        fail(model_flags(in) + " " + model_values(in) + ": model gives A = " + fmt_num(a) +
             ", B = " + fmt_num(b) + " (allowed: finite, B > 0)");
    }
    g.a = gg::Mat::Constant(1, 1, a);
    g.b = gg::Mat::Constant(1, 1, b);
    g.c = gg::Mat::Constant(1, 1, 1.0);
    g.d = gg::Mat::Constant(1, 1, 0.0);
    g.u_max = in.max_voltage;
    g.r_max = a < 0.0 ? -b * g.u_max / a : k_r_max_cap_rad_s;

    g.vel_frac = choose_frac(g.r_max, model_flags(in) + " " + model_values(in) +
                                          ": free speed r_max (rad/s)");
    g.volt_frac = choose_frac(g.u_max, "--max-voltage");
    // Limits round toward zero: the fixed build never accepts more than the float one.
    g.q_u_max = static_cast<int32_t>(std::floor(std::ldexp(g.u_max, g.volt_frac)));
    g.q_r_max = static_cast<int32_t>(std::floor(std::ldexp(g.r_max, g.vel_frac)));

    const gg::Mat q_lqr = gg::cost_matrix(Eigen::VectorXd::Constant(1, in.qelms));
    const gg::Mat r_lqr = gg::cost_matrix(Eigen::VectorXd::Constant(1, in.relms));
    const gg::Mat q_kf = gg::cov_matrix(Eigen::VectorXd::Constant(1, in.model_std));
    const gg::Mat r_kf = gg::cov_matrix(Eigen::VectorXd::Constant(1, in.meas_std));

    for (double dt : in.dts) {
        Rate rt;
        rt.dt = dt;
        rt.hz = std::lround(1.0 / dt);
        const std::string at = "--dt " + fmt_num(dt);
        gg::discretize_ab(g.a, g.b, dt, &rt.ad, &rt.bd);
        gg::Mat ad_kf, qd;
        gg::discretize_aq(g.a, q_kf, dt, &ad_kf, &qd);
        if (!rt.ad.allFinite() || !rt.bd.allFinite() || !ad_kf.allFinite() || !qd.allFinite()) {
            fail(model_flags(in) + " " + model_values(in) + ": A = " + fmt_num(a) + " at " + at +
                 ": discretization is not finite (allowed: |A|*dt small enough for e^(|A|*dt))");
        }

        gg::Mat k;
        gg::DareError e = gg::lqr_gain(rt.ad, rt.bd, q_lqr, r_lqr, &k, &rt.lqr_s);
        if (e != gg::DareError::None) {
            dare_fail(e, "LQR at " + at, "--qelms " + fmt_num(in.qelms),
                      "--relms " + fmt_num(in.relms), model_flags(in) + " " + model_values(in));
        }
        if (in.input_delay > 0.0) {
            std::string why =
                gg::latency_compensate(rt.ad, rt.bd, k, dt, in.input_delay, &rt.lqr_k);
            if (!why.empty()) {
                fail("--input-delay: " + fmt_num(in.input_delay) + " at " + at + ": " + why);
            }
        } else {
            rt.lqr_k = k;
        }

        gg::Mat rd = gg::discretize_r(r_kf, dt);
        e = gg::kalman_gain(ad_kf, g.c, qd, rd, &rt.kalman_k, &rt.kalman_p);
        if (e != gg::DareError::None) {
            if (e == gg::DareError::ABNotStabilizable) {
                fail(model_flags(in) + " " + model_values(in) + ": Kalman filter at " + at +
                     ": The (A, C) pair is not detectable.");
            }
            dare_fail(e, "Kalman filter at " + at, "--model-std " + fmt_num(in.model_std),
                      "--meas-std " + fmt_num(in.meas_std),
                      model_flags(in) + " " + model_values(in));
        }
        gg::plant_inversion(rt.ad, rt.bd, &rt.ff_r, &rt.ff_rprev);
        rt.enc_vel = 2.0 * k_pi / (static_cast<double>(in.counts_per_rev) * dt);

        const gg::Mat *all[] = {&rt.ad,       &rt.bd,       &rt.lqr_k, &rt.lqr_s,
                                &rt.kalman_k, &rt.kalman_p, &rt.ff_r,  &rt.ff_rprev};
        for (const gg::Mat *mp : all) {
            if (!mp->allFinite()) {
                fail(model_flags(in) + " " + model_values(in) + ": gains at " + at +
                     " are not finite (allowed: a model whose gains fit in double precision)");
            }
        }

        const int vf = g.vel_frac, uf = g.volt_frac;
        const std::string w = at + ": fixed-point ";
        rt.q_ad = quantize(rt.ad(0, 0), vf, vf, w + "ad");
        rt.q_bd = quantize(rt.bd(0, 0), uf, vf, w + "bd");
        rt.q_kalman_k = quantize(rt.kalman_k(0, 0), vf, vf, w + "kalman_k");
        rt.q_lqr_k = quantize(rt.lqr_k(0, 0), vf, uf, w + "lqr_k");
        rt.q_ff_r = quantize(rt.ff_r(0, 0), vf, uf, w + "ff_r");
        rt.q_ff_rprev = quantize(rt.ff_rprev(0, 0), vf, uf, w + "ff_rprev");
        rt.q_enc_vel = quantize(rt.enc_vel, 0, vf, w + "enc_vel");
        g.rates.push_back(rt);
    }
    return g;
}

// ---------------------------------------------------------------- JSON

std::string json_mat(const gg::Mat &m) {
    std::string s = "[";
    for (Eigen::Index i = 0; i < m.rows(); ++i) {
        s += i ? ", [" : "[";
        for (Eigen::Index j = 0; j < m.cols(); ++j) {
            s += (j ? ", " : "") + fmt_num(m(i, j));
        }
        s += "]";
    }
    return s + "]";
}

std::string json_str(const std::string &s) {
    std::string o = "\"";
    for (char c : s) {
        if (c == '"' || c == '\\') {
            o += '\\';
        }
        o += c;
    }
    return o + "\"";
}

std::string json_q(const QCoef &q) {
    return "{\"mul\": " + std::to_string(q.mul) + ", \"shift\": " + std::to_string(q.shift) + "}";
}

std::string json_rate(const Gains &g, const Rate &r, const std::string &ind) {
    std::string s;
    auto kv = [&](const char *k, const std::string &v) {
        s += ind + "\"" + k + "\": " + v + ",\n";
    };
    kv("dt", fmt_num(r.dt));
    kv("Ad", json_mat(r.ad));
    kv("Bd", json_mat(r.bd));
    kv("ad_m1", fmt_num(r.ad(0, 0) - 1.0));
    kv("lqr_K", json_mat(r.lqr_k));
    kv("lqr_S", json_mat(r.lqr_s));
    kv("kalman_K", json_mat(r.kalman_k));
    kv("kalman_P", json_mat(r.kalman_p));
    kv("ff_r", json_mat(r.ff_r));
    kv("ff_rprev", json_mat(r.ff_rprev));
    kv("u_max", fmt_num(g.u_max));
    kv("r_max", fmt_num(g.r_max));
    kv("enc_vel", fmt_num(r.enc_vel));
    s += ind + "\"fixed\": {\"vel_frac\": " + std::to_string(g.vel_frac) +
         ", \"volt_frac\": " + std::to_string(g.volt_frac) +
         ", \"u_max\": " + std::to_string(g.q_u_max) + ", \"r_max\": " + std::to_string(g.q_r_max) +
         ",\n" + ind + "  \"ad\": " + json_q(r.q_ad) + ", \"bd\": " + json_q(r.q_bd) +
         ", \"kalman_k\": " + json_q(r.q_kalman_k) + ",\n" + ind +
         "  \"lqr_k\": " + json_q(r.q_lqr_k) + ", \"ff_r\": " + json_q(r.q_ff_r) +
         ", \"ff_rprev\": " + json_q(r.q_ff_rprev) + ", \"enc_vel\": " + json_q(r.q_enc_vel) + "}";
    return s;
}

std::string json_doc(const Inputs &in, const Gains &g, uint32_t hash) {
    std::string s = "{\n  \"inputs\": {";
    bool first = true;
    for (const auto &p : canonical(in)) {
        std::string v;
        if (p.first == "model" || p.first == "motor") {
            v = json_str(p.second);
        } else if (p.first == "dt") {
            v = "[";
            for (size_t i = 0; i < in.dts.size(); ++i) {
                v += (i ? ", " : "") + fmt_num(in.dts[i]);
            }
            v += "]";
        } else {
            v = p.second;
        }
        s += std::string(first ? "" : ", ") + json_str(p.first) + ": " + v;
        first = false;
    }
    char hb[16];
    std::snprintf(hb, sizeof hb, "0x%08" PRIx32, hash);
    s += "},\n  \"hash\": \"" + std::string(hb) + "\",\n";
    s += "  \"A\": " + json_mat(g.a) + ",\n  \"B\": " + json_mat(g.b) + ",\n";
    s += "  \"C\": " + json_mat(g.c) + ",\n  \"D\": " + json_mat(g.d) + ",\n";
    s += json_rate(g, g.rates[0], "  ") + ",\n  \"rates\": {\n";
    for (size_t i = 0; i < g.rates.size(); ++i) {
        s += "    \"" + std::to_string(g.rates[i].hz) + "\": {\n" +
             json_rate(g, g.rates[i], "      ") + "\n    }" +
             (i + 1 < g.rates.size() ? ",\n" : "\n");
    }
    s += "  }\n}\n";
    return s;
}

// ---------------------------------------------------------------- C header

// A float literal that parses to exactly (float)v.
std::string c_float(double v) {
    const float f = static_cast<float>(v);
    char buf[64];
    for (int prec = 6; prec <= 9; ++prec) { // shortest text that reads back as f
        std::snprintf(buf, sizeof buf, "%.*g", prec, static_cast<double>(f));
        if (std::strtof(buf, nullptr) == f) {
            break;
        }
    }
    std::string s = buf;
    if (s.find_first_of(".en") == std::string::npos) {
        s += ".0";
    }
    return s + "f";
}

std::string c_q(const char *name, const QCoef &q) {
    return std::string(".") + name + " = {.mul = " + std::to_string(q.mul) +
           ", .shift = " + std::to_string(q.shift) + "}";
}

// The header names each rate by HZ and the firmware runs at exactly 1/HZ: a period that is
// not 1/HZ would run gains computed for another period. (JSON keeps any dt: SysId replays
// logs at whatever period they were recorded.)
void require_whole_hz(const Inputs &in) {
    for (double dt : in.dts) {
        const double hz = std::round(1.0 / dt);
        if (std::fabs(dt * hz - 1.0) > 1e-9) {
            fail("--dt: " + fmt_num(dt) + " is not 1/HZ s for a whole number HZ, as --header " +
                 "needs (allowed: 1/HZ, e.g. 0.02 = 1/50, 0.001 = 1/1000)");
        }
    }
}

std::string header_doc(const Inputs &in, const Gains &g, uint32_t hash) {
    std::string s = "/*\n * fw_gains (generated by tools/gaingen, do not edit).\n *\n"
                    " * Inputs (canonical text; FW_GAINS_HASH is its FNV-1a 32):\n";
    for (const auto &p : canonical(in)) {
        s += " *   " + p.first + "=" + p.second + "\n";
    }
    s += " */\n#ifndef FW_GAINS_GENERATED_H\n#define FW_GAINS_GENERATED_H\n\n";
    s += "/* Angle brackets: the contract header has the same file name as this one. */\n"
         "#include <fw_gains.h>\n#ifndef FW_GAINS_H\n"
         "#error \"generated gains need firmware/control/fw_gains.h on the include path\"\n"
         "#endif\n\n";
    char hb[48];
    std::snprintf(hb, sizeof hb, "0x%08" PRIx32 "u", hash);
    s += "#define FW_GAINS_HASH " + std::string(hb) + "\n";
    s += "#define FW_GAINS_COUNTS_PER_REV " + std::to_string(in.counts_per_rev) + "u\n";
    s += "#define FW_GAINS_U_MAX_V " + c_float(g.u_max) + "\n";
    s += "#define FW_GAINS_R_MAX_RAD_S " + c_float(g.r_max) + "\n";
    // Mechanical time constant -1/A (ceil, ms): how long the plant may legitimately take to
    // answer the input; the app's encoder plausibility check scales with it. A = 0 (kV = 0)
    // has no time constant: one minute stands in.
    const double a_cont = g.a(0, 0);
    const double tau_ms = a_cont < 0.0 ? std::ceil(-1000.0 / a_cont) : 60000.0;
    s += "#define FW_GAINS_PLANT_TAU_MS " +
         std::to_string(static_cast<long>(tau_ms < 60000.0 ? tau_ms : 60000.0)) + "u\n";
    s += "#define FW_GAINS_INPUT_DELAY_S " + c_float(in.input_delay) + "\n";
    s += "#define FW_GAINS_VEL_FRAC " + std::to_string(g.vel_frac) + "u\n";
    s += "#define FW_GAINS_VOLT_FRAC " + std::to_string(g.volt_frac) + "u\n";
    s += "#define FW_GAINS_FIRST_HZ " + std::to_string(g.rates[0].hz) + "\n";
    s += "#define FW_GAINS_N_RATES " + std::to_string(g.rates.size()) + "u\n\n";
    s += "/* FW_GAINS_F32_INIT_HZ(FW_CONTROL_HZ) -> FW_GAINS_F32_<HZ>HZ_INIT (same for Q). */\n"
         "#define FW_GAINS_F32_INIT_HZ(hz) FW_GAINS_F32_INIT_HZ_(hz)\n"
         "#define FW_GAINS_F32_INIT_HZ_(hz) FW_GAINS_F32_##hz##HZ_INIT\n"
         "#define FW_GAINS_Q_INIT_HZ(hz) FW_GAINS_Q_INIT_HZ_(hz)\n"
         "#define FW_GAINS_Q_INIT_HZ_(hz) FW_GAINS_Q_##hz##HZ_INIT\n";
    for (const Rate &r : g.rates) {
        const std::string hz = std::to_string(r.hz);
        // One designated initializer per line; every line but the last continues the macro.
        auto macro = [&s](const std::string &name, const std::vector<std::string> &fields) {
            s += "#define " + name + " \\\n    { \\\n";
            for (size_t i = 0; i < fields.size(); ++i) {
                s += "        " + fields[i] + (i + 1 < fields.size() ? ", \\\n" : " \\\n");
            }
            s += "    }\n";
        };
        s += "\n/* " + hz + " Hz, dt = " + fmt_num(r.dt) + " s */\n";
        s += "#define FW_GAINS_HAVE_" + hz + "HZ 1\n";
        macro("FW_GAINS_F32_" + hz + "HZ_INIT",
              {".dt_s = " + c_float(r.dt), ".ad = " + c_float(r.ad(0, 0)),
               ".bd = " + c_float(r.bd(0, 0)), ".kalman_k = " + c_float(r.kalman_k(0, 0)),
               ".lqr_k = " + c_float(r.lqr_k(0, 0)), ".ff_r = " + c_float(r.ff_r(0, 0)),
               ".ff_rprev = " + c_float(r.ff_rprev(0, 0)), ".u_max = " + c_float(g.u_max),
               ".r_max = " + c_float(g.r_max), ".enc_vel = " + c_float(r.enc_vel),
               ".ad_m1 = " + c_float(r.ad(0, 0) - 1.0)});
        macro("FW_GAINS_Q_" + hz + "HZ_INIT",
              {".vel_frac = " + std::to_string(g.vel_frac),
               ".volt_frac = " + std::to_string(g.volt_frac),
               ".u_max = " + std::to_string(g.q_u_max), ".r_max = " + std::to_string(g.q_r_max),
               c_q("ad", r.q_ad), c_q("bd", r.q_bd), c_q("kalman_k", r.q_kalman_k),
               c_q("lqr_k", r.q_lqr_k), c_q("ff_r", r.q_ff_r), c_q("ff_rprev", r.q_ff_rprev),
               c_q("enc_vel", r.q_enc_vel)});
    }
    s += "\n#endif /* FW_GAINS_GENERATED_H */\n";
    return s;
}

// Temp file in the same directory, then rename: readers see the old file or the new one.
void write_atomic(const std::string &path, const std::string &text) {
    std::string tmp = path + ".tmp." + std::to_string(getpid());
    FILE *f = std::fopen(tmp.c_str(), "wb");
    if (!f) {
        fail("--header: cannot create '" + tmp + "': " + std::strerror(errno));
    }
    bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
    ok = (std::fflush(f) == 0) && ok;
    ok = (fsync(fileno(f)) == 0) && ok;
    ok = (std::fclose(f) == 0) && ok;
    if (!ok || std::rename(tmp.c_str(), path.c_str()) != 0) {
        int err = errno;
        std::remove(tmp.c_str());
        fail("--header: cannot write '" + path + "': " + std::strerror(err));
    }
}

const char k_usage[] =
    "usage: gaingen (--kv V --ka A | --motor NAME [--motor-count N] --moi J --gearing G)\n"
    "               --dt S[,S...] --qelms X --relms U --model-std S --meas-std S\n"
    "               [--max-voltage V] [--input-delay S] [--counts-per-rev N]\n"
    "               [--config FILE] [--json] [--header OUT.h]\n"
    "Flags override keys of the same name in --config (key = value, '#' comments).\n"
    "See tools/gaingen/README.md.\n";

} // namespace

int main(int argc, char **argv) {
    try {
        RawMap cli;
        std::string config, header;
        bool json = false;
        for (int i = 1; i < argc; ++i) {
            std::string arg = argv[i];
            std::string val;
            bool has_val = false;
            size_t eq = arg.find('=');
            if (arg.rfind("--", 0) == 0 && eq != std::string::npos) {
                val = arg.substr(eq + 1);
                arg = arg.substr(0, eq);
                has_val = true;
            }
            auto next = [&]() -> std::string {
                if (has_val) {
                    return val;
                }
                // A following flag is not a value ("--relms --json"); negatives have one dash.
                if (i + 1 >= argc || std::strncmp(argv[i + 1], "--", 2) == 0) {
                    fail(arg + ": missing value");
                }
                return argv[++i];
            };
            if (arg == "--help" || arg == "-h") {
                std::fputs(k_usage, stdout);
                return 0;
            } else if (arg == "--json") {
                if (has_val) {
                    fail("--json: takes no value");
                }
                json = true;
            } else if (arg == "--header") {
                header = next();
                if (header.empty()) {
                    fail("--header: empty path");
                }
            } else if (arg == "--config") {
                if (!config.empty()) {
                    fail("--config: given twice");
                }
                config = next();
            } else if (const KeyDef *k = key_by_flag(arg)) {
                if (cli.count(k->key)) {
                    fail(arg + ": given twice");
                }
                cli[k->key] = Raw{next(), arg};
            } else {
                fail(arg + ": unknown flag (see gaingen --help)");
            }
        }
        RawMap merged;
        if (!config.empty()) {
            read_config(config, &merged);
        }
        for (const auto &p : cli) {
            merged[p.first] = p.second;
        }
        if (!json && header.empty()) {
            fail("--json/--header: no output asked for (give --json, --header OUT.h or both)");
        }
        const Inputs in = typed_inputs(merged);
        if (!header.empty()) {
            require_whole_hz(in);
        }
        std::string text;
        for (const auto &p : canonical(in)) {
            text += p.first + "=" + p.second + "\n";
        }
        const uint32_t hash = fnv1a32(text);
        const Gains g = compute(in);
        const std::string js = json ? json_doc(in, g, hash) : "";
        if (!header.empty()) {
            write_atomic(header, header_doc(in, g, hash));
        }
        if (json) {
            std::fputs(js.c_str(), stdout);
            if (std::fflush(stdout) != 0) {
                return 1;
            }
        }
        return 0;
    } catch (const BadInput &e) {
        std::fprintf(stderr, "gaingen: %s\n", e.msg.c_str());
        return 2;
    }
}
