#pragma once
// Design time: reading, writing and validating the tunings of tuning_types.hpp from the
// configuration tables [supervisor], [lqr], [mpc], [smc], [mpc_act], [smc_exp], [alloc], [engine],
// [monitor] and the controller name (bad values throw difflock::InputError with file, line and
// key).

#include <string_view>

#include "difflock/common/config.hpp"
#include "difflock/control/tuning_types.hpp"

namespace difflock::control {

ControllerKind parse_controller_kind(std::string_view name, const InputLocation& where = {});

/// Each reads one table, checks ranges (negative, NaN, wrong array size, unknown
/// key/choice -> InputError with file/line/key) and calls finish() on it.
SupervisorConfig read_supervisor(const ConfigTable& table);
LqrTuning read_lqr(const ConfigTable& table);
MpcTuning read_mpc(const ConfigTable& table);
SmcTuning read_smc(const ConfigTable& table);
MpcActTuning read_mpc_act(const ConfigTable& table);
SmcExpTuning read_smc_exp(const ConfigTable& table);
AllocTuning read_alloc(const ConfigTable& table);
EngineConfig read_engine(const ConfigTable& table);
/// The thresholds of [monitor] over `nominal` (whose actuator response is kept).
ActuatorMonitorConfig read_monitor(const ConfigTable& table, const ActuatorMonitorConfig& nominal);

/// Reads [supervisor], [lqr], [mpc], [smc], [mpc_act], [smc_exp], [alloc], [engine], [monitor] from
/// the root (absent tables give the defaults). The controller kind is not in a table (the
/// simulator's --controller / [sim] choose it); `controller` is kept. Does not call root.finish().
ControlConfig from_config(const ConfigTable& root, ControllerKind controller = ControllerKind::smc);
/// Writes the six tables (every key) into the root table.
void to_config(const ControlConfig& config, toml::table& root);

void write_supervisor(const SupervisorConfig& c, toml::table& t);
void write_lqr(const LqrTuning& c, toml::table& t);
void write_mpc(const MpcTuning& c, toml::table& t);
void write_smc(const SmcTuning& c, toml::table& t);
void write_mpc_act(const MpcActTuning& c, toml::table& t);
void write_smc_exp(const SmcExpTuning& c, toml::table& t);
void write_alloc(const AllocTuning& c, toml::table& t);
void write_engine(const EngineConfig& c, toml::table& t);
void write_monitor(const ActuatorMonitorConfig& c, toml::table& t);

/// Design-time consistency check of a programmatically filled config (the readers already
/// guarantee it). Throws InputError naming the offending key.
void validate(const ControlConfig& config);

}  // namespace difflock::control
