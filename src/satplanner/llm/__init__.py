"""SATPlanner's LLM side (paper, Fig. 3): the Prompt Manager, the LLM client and the LLM reasoners.

* :mod:`~satplanner.llm.prompt_manager` — o = o_system + o_memory + o_sensor (Eq. 1), from
  versioned template files in ``satplanner/llm/prompts/``;
* :mod:`~satplanner.llm.client` — any OpenAI-compatible endpoint through the official SDK
  (reasoning models, structured output with fallback, retries, latency and tokens);
* :mod:`~satplanner.llm.parsing` — robust parsing of the model's JSON answer;
* :mod:`~satplanner.llm.cache` — the SQLite response cache behind ``--llm-cache`` and replay;
* :mod:`~satplanner.llm.local_server` — ``--local-model FILE.gguf`` through xllamacpp;
* :mod:`~satplanner.llm.secrets` — the API key is redacted from everything written;
* :mod:`~satplanner.llm.reasoners` — the ``llm``, ``hybrid`` and ``replay`` reasoners.
"""
