"""Test doubles that are part of the product: a scripted OpenAI-compatible server (:mod:`.llm_server`).

The LLM tests and the LLM leaderboard's two bounds (an *oracle* model that answers ``rule``'s choice and a
*random* model that picks uniformly among the legal answers) talk to it over real HTTP through the official
SDK, exactly as to a model.
"""
