"""SATPlanner, the agent of the paper's Section IV (Fig. 3), one module per concept.

* :mod:`~satplanner.agent.window` — the Adaptive Observation Window (Section IV-C);
* :mod:`~satplanner.agent.memory` — Memory: context management with the seven-field state
  summary, and the local memory database indexed by grid coordinates (Section IV-B);
* :mod:`~satplanner.agent.reasoner` — the Reasoning interface and the reasoner registry;
* :mod:`~satplanner.agent.rule` — the embedded deterministic ``rule`` reasoner (not an LLM);
* :mod:`~satplanner.agent.selfcheck` — Self-Check of each decision before it is executed;
* :mod:`~satplanner.agent.agent` — the loop Sensors → Memory → window → Reasoning → Self-Check → Controller;
* :mod:`~satplanner.agent.trace` — the per-turn JSONL trace.

The Sensors are :mod:`satplanner.sim.sensors`, the POMDP is :mod:`satplanner.sim.env` and the
Controller hand-off is :mod:`satplanner.sim.executor`.
"""
