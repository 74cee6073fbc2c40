"""The fast engine of slamnav's deep RL (``DDPGConfig(engine="fast")``, ``DQNConfig(engine="fast")``,
the defaults). Nothing here is needed to understand the algorithms: read
:meth:`slamnav.rl.ddpg.DDPG.reference_update` and :meth:`slamnav.rl.dqn.DQN.update` instead.

Each module names the reference it must equal, and a test compares the two:

* :mod:`~slamnav.rl.fast.backprop` hand-derived forward/backward passes of the plain actor and
  critic -- must equal autograd through :mod:`slamnav.rl.networks` (tests/test_rl_ddpg.py);
* :mod:`~slamnav.rl.fast.adam`     ``fused_adam_step``: torch's fused Adam kernel without its
  Python bookkeeping -- must equal ``torch.optim.Adam(fused=True).step()`` bit for bit
  (tests/test_rl_optim.py);
* :mod:`~slamnav.rl.fast.ddpg`     the whole fast DDPG update -- must equal
  ``DDPG.reference_update`` to float32 rounding (tests/test_rl_engines.py).
"""
