"""The exported FMU in OSP's libcosim (libcosimpy) as written, connected to a
controller FMU built with pythonfmu through a VariableGroupConnection: the
controller's `valve_commands` (Generic) drive the crane's, so libcosim must
find the crane's OSP description (`<modelName>_OspModelDescription.xml`
beside the FMU) and accept its groups.

usage: check_osp_groups.py CRANE_FMU OUTDIR
"""
import os
import subprocess
import sys

from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimObserver import CosimObserver

crane_fmu, out = sys.argv[1], sys.argv[2]
folder = os.path.dirname(os.path.abspath(crane_fmu))
TARGET = 2.7


def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)


with open(os.path.join(out, "plc.py"), "w") as f:
    f.write(f'''
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class plc(Fmi2Slave):
    """A P controller holding the main cylinder's stroke at {TARGET} m."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.main_x = 0.0
        self.target = {TARGET}
        self.main_u = 0.0
        self.knuckle_u = 0.0
        self.slew_u = 0.0
        self.winch_u = 0.0
        self.register_variable(Real("main_x", causality=Fmi2Causality.input))
        self.register_variable(Real("target", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.fixed))
        for n in ["main_u", "knuckle_u", "slew_u", "winch_u"]:
            self.register_variable(Real(n, causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        self.main_u = max(-1.0, min(1.0, 4.0 * (self.target - self.main_x)))
        return True
''')
built = subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", "plc.py", "-d", folder],
                       cwd=out, capture_output=True, text=True)
if built.returncode != 0:
    fail(f"pythonfmu build: {built.stderr}")
with open(os.path.join(folder, "plc_OspModelDescription.xml"), "w") as f:
    f.write("""<?xml version="1.0" encoding="utf-8"?>
<OspModelDescription xmlns="https://open-simulation-platform.com/OspModelDescription/1.0.0" version="1.0">
  <VariableGroups>
    <Generic name="valve_commands">
      <Variable ref="main_u"/>
      <Variable ref="knuckle_u"/>
      <Variable ref="slew_u"/>
      <Variable ref="winch_u"/>
    </Generic>
  </VariableGroups>
</OspModelDescription>
""")
with open(os.path.join(folder, "OspSystemStructure.xml"), "w") as f:
    f.write(f"""<?xml version="1.0" encoding="utf-8"?>
<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">
  <BaseStepSize>0.01</BaseStepSize>
  <Algorithm>fixedStep</Algorithm>
  <Simulators>
    <Simulator name="crane" source="{os.path.basename(crane_fmu)}" stepSize="0.01"/>
    <Simulator name="plc" source="plc.fmu" stepSize="0.01"/>
  </Simulators>
  <Connections>
    <VariableGroupConnection>
      <VariableGroup simulator="plc" name="valve_commands"/>
      <VariableGroup simulator="crane" name="valve_commands"/>
    </VariableGroupConnection>
    <VariableConnection>
      <Variable simulator="crane" name="main_x"/>
      <Variable simulator="plc" name="main_x"/>
    </VariableConnection>
  </Connections>
</OspSystemStructure>
""")
try:
    ex = CosimExecution.from_osp_config_file(folder)
except Exception as e:  # libcosim's own message
    fail(f"libcosim refused the system structure: {e}")
crane = ex.slave_index_from_instance_name("crane")
plc = ex.slave_index_from_instance_name("plc")
cv = {v.name.decode(): v for v in ex.slave_variables(crane)}
pv = {v.name.decode(): v for v in ex.slave_variables(plc)}
obs = CosimObserver.create_last_value()
ex.add_observer(obs)
ex.step(1)
start = obs.last_real_values(crane, [cv["main_x"].reference])[0]
ex.step(299)
main_x, u_cmd = obs.last_real_values(crane, [cv["main_x"].reference, cv["main_u_cmd"].reference])
plc_u = obs.last_real_values(plc, [pv["main_u"].reference])[0]
if abs(TARGET - main_x) > 0.3 * abs(TARGET - start) or abs(TARGET - main_x) > 0.05:
    fail(f"the controller FMU did not drive the crane: main_x {start} -> {main_x}, target {TARGET}")
if u_cmd == 0.0 or plc_u == 0.0:
    fail(f"no command went through the group connection: crane {u_cmd}, plc {plc_u}")
print(f"libcosim VariableGroupConnection: the pythonfmu controller moved main_x {start:.4f} -> "
      f"{main_x:.4f} m (target {TARGET}); the crane's command {u_cmd:.4f}, the controller's {plc_u:.4f}")
print("OSP group checks passed")
