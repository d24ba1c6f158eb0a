//! Swarm tests land with the swarm engine.
