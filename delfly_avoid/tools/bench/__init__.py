# Copyright 2026 delfly_avoid developers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
Benchmarks and probes: what ``make bench`` and ``make faults SOAK=...`` run, not user tools.

* :mod:`.textons`, :mod:`.optic_flow`, :mod:`.sim`: per-frame time of each core;
* :mod:`.latency` (with :mod:`.latency_probe`): command to MAVLink latency of the
  controller and bridge;
* :mod:`.pipeline`: the whole pipeline in real time (latency, CPU, RSS), with a soak mode;
* :mod:`.plumbing`: the same graph with the per-frame work replaced by a busy wait, the
  executor's floor.

Each runs as ``python -m delfly_avoid.tools.bench.<name>``.
"""
