"""Runs a cranetwin FMU in OSP's libcosim (libcosimpy), a second importer.

usage: check_osp.py FMU OUTDIR

Loads the FMU from an OSP system structure (OspSystemStructure.xml written
beside it, a payload mass as an initial value), overrides the main valve
command with 0.6 from the start and steps 3 s at 10 ms; writes the last
values of every output to OUTDIR/osp.csv (`name,value`), which the caller
compares with `cranetwin run --replay` of the same command.
"""
import os
import sys

from libcosimpy.CosimEnums import CosimVariableType
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimManipulator import CosimManipulator
from libcosimpy.CosimObserver import CosimObserver

fmu, outdir = sys.argv[1], sys.argv[2]
folder = os.path.dirname(os.path.abspath(fmu))
with open(os.path.join(folder, "OspSystemStructure.xml"), "w") as f:
    f.write(f"""<?xml version="1.0" encoding="utf-8"?>
<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">
  <BaseStepSize>0.01</BaseStepSize>
  <Algorithm>fixedStep</Algorithm>
  <Simulators>
    <Simulator name="crane" source="{os.path.basename(fmu)}" stepSize="0.01">
      <InitialValues>
        <InitialValue variable="payload_mass_kg"><Real value="6000.0"/></InitialValue>
      </InitialValues>
    </Simulator>
  </Simulators>
</OspSystemStructure>
""")
execution = CosimExecution.from_osp_config_file(folder)
index = execution.slave_index_from_instance_name("crane")
variables = {v.name.decode(): v for v in execution.slave_variables(index)}
observer = CosimObserver.create_last_value()
execution.add_observer(observer)
manipulator = CosimManipulator.create_override()
execution.add_manipulator(manipulator)
manipulator.slave_real_values(index, [variables["main_command"].reference], [0.6])
execution.step(300)
outputs = [n for n, v in variables.items() if v.causality == 2 and v.type == CosimVariableType.REAL.value]
values = observer.last_real_values(index, [variables[n].reference for n in outputs])
# flags (payload_contact) are Boolean outputs: read as such, written 1.0 / 0.0 as in the CSV
flags = [n for n, v in variables.items() if v.causality == 2 and v.type == CosimVariableType.BOOLEAN.value]
flag_values = observer.last_boolean_values(index, [variables[n].reference for n in flags])
with open(os.path.join(outdir, "osp.csv"), "w") as f:
    for n, v in zip(outputs, values):
        f.write(f"{n},{float(v)!r}\n")
    for n, v in zip(flags, flag_values):
        f.write(f"{n},{float(bool(v))!r}\n")
print(f"libcosim: {len(outputs)} Real and {len(flags)} Boolean outputs after 300 steps")
