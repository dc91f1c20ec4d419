-- One SSP archive of the closed loop under OMSimulator (a fixed-step
-- co-simulation of both FMUs at the SSD's base step): tip-in A (the driver
-- demand steps from -20 to 80 N.m at 0.1 s), and the anti-jerk mode the
-- archive's parameter binding set, read back from the ECU. From the
-- repository root (docs/fmu.md, "Testing in OMSimulator by hand"):
--   MODE=shaping OMSimulator tests/hosts/omsimulator_ssp.lua
-- MODE: off, shaping, damping or both; unset, the default archive.
local mode = os.getenv("MODE")
local system = mode and ("DrivelineWithEcu_" .. mode) or "DrivelineWithEcu"
local archive = "target/fmu/" .. system .. ".ssp"

os.execute("mkdir -p target/omsimulator")
oms_setTempDirectory("target/omsimulator/tmp-" .. system)
local model = oms_importFile(archive)
local root = model .. "." .. system
oms_setResultFile(model, "")
oms_setStopTime(model, 0.6)
oms_instantiate(model)
oms_setReal(root .. ".ecu.driver.torqueDemand", -20.0)
oms_setReal(root .. ".driveline.clunk.windowStart", 0.1)
oms_initialize(model)
oms_stepUntil(model, 0.1)
oms_setReal(root .. ".ecu.driver.torqueDemand", 80.0)
oms_stepUntil(model, 0.6)
print(string.format(
  "%s: antiJerk.mode %d, Q1 %.3f rpm, Q3 %.2f N.m, %d final-drive impacts",
  archive,
  oms_getInteger(root .. ".ecu.antiJerk.mode"),
  oms_getReal(root .. ".driveline.clunk.Q1"),
  oms_getReal(root .. ".driveline.clunk.Q3"),
  oms_getInteger(root .. ".driveline.clunk.impacts")))
oms_terminate(model)
oms_delete(model)
