# RL Zoo hyperparameters (rl_zoo3 format, keyed by env id) for SAC on the hev_gym envs:
#   python -m rl_zoo3.train --algo sac --env HEVLap-v0 --gym-packages hev_gym -conf agents/hyperparams/sac.yml
HEVCycle-v0:
  env_kwargs:
    cycle: WLTC
    control: split
    objective: soc_corrected
    preview_s: 10
  n_envs: 1
  n_timesteps: !!float 2e5
  policy: MlpPolicy
  normalize: "{'norm_obs': True, 'norm_reward': True, 'gamma': 0.9}"
  learning_rate: !!float 3e-4
  buffer_size: 300000
  batch_size: 256
  gamma: 0.9
  tau: 0.005
  learning_starts: 2000
  train_freq: 1
  gradient_steps: 2
  policy_kwargs: "dict(net_arch=[64, 64])"

HEVLap-v0:
  env_kwargs:
    chassis: point
    control: split
  n_envs: 1
  n_timesteps: !!float 2e5
  policy: MlpPolicy
  normalize: "{'norm_obs': True, 'norm_reward': True, 'gamma': 0.995}"
  learning_rate: !!float 3e-4
  buffer_size: 200000
  batch_size: 256
  gamma: 0.995
  tau: 0.005
  learning_starts: 1000
  train_freq: 1
  gradient_steps: 1
  policy_kwargs: "dict(net_arch=[64, 64])"
