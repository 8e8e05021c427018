"""The sortie folder: its layout and phase (folder), cards and slots (slot), the model store
(store), debriefs, the event log, the writer's lock, export and discovery of sortie folders."""
