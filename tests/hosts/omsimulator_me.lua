-- DrivelineClunk in Model Exchange under OMSimulator (CVODE), driven by one of
-- the paper's input files, the clunk window from the event on. Run from the
-- repository root (docs/fmu.md, "Testing in OMSimulator by hand"):
--   FMU=target/fmu/DrivelineClunk.fmu EVENT=tipin_B TOLERANCE=1e-6 OUTPUT=1e-3 \
--     OMSimulator --mode=me tests/hosts/omsimulator_me.lua
-- The input table is the scenario's CSV without the quotes around its header,
-- which OMSimulator's table reader keeps as part of the names.
local fmu = os.getenv("FMU") or "target/fmu/DrivelineClunk.fmu"
local event = os.getenv("EVENT") or "tipin_B"
local tolerance = tonumber(os.getenv("TOLERANCE") or "1e-6")
local output = tonumber(os.getenv("OUTPUT") or "1e-3")

local work = "target/omsimulator"
os.execute("mkdir -p " .. work)
local table_file = work .. "/" .. event .. "_in.csv"
local source = assert(io.open("docs/paper/scenarios/" .. event .. "_in.csv"))
local copy = assert(io.open(table_file, "w"))
copy:write((source:read("a"):gsub('"', "")))
source:close()
copy:close()

oms_setTempDirectory(work .. "/tmp-" .. event)
oms_newModel("model")
oms_addSystem("model.root", oms_system_sc)
oms_addSubModel("model.root.driveline", fmu)
oms_addSubModel("model.root.input", table_file)
oms_addConnection("model.root.input.engineTorque", "model.root.driveline.engineTorque")
oms_addConnection("model.root.input.roadDragTorque", "model.root.driveline.roadDragTorque")
oms_setResultFile("model", work .. "/" .. event .. ".csv")
oms_setStartTime("model", 0.0)
oms_setStopTime("model", 0.6)
oms_setTolerance("model.root", tolerance)
-- The output interval bounds CVODE's step, as fmusim's does.
oms_setVariableStepSize("model.root", 1e-6, 1e-12, output)
oms_instantiate("model")
oms_setReal("model.root.driveline.clunk.windowStart", 0.1)
oms_initialize("model")
oms_simulate("model")
print(string.format(
  "%s rtol %g output %g: Q1 %.4f rpm, Q2 %.2f rad/s2, Q3 %.3f N.m, Q4 %d",
  event, tolerance, output,
  oms_getReal("model.root.driveline.clunk.Q1"),
  oms_getReal("model.root.driveline.clunk.Q2"),
  oms_getReal("model.root.driveline.clunk.Q3"),
  oms_getInteger("model.root.driveline.clunk.Q4")))
oms_terminate("model")
oms_delete("model")
