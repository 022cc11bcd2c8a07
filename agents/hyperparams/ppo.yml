# RL Zoo hyperparameters (rl_zoo3 format, keyed by env id) for PPO on the hev_gym envs:
#   python -m rl_zoo3.train --algo ppo --env HEVCycle-v0 --gym-packages hev_gym -conf agents/hyperparams/ppo.yml
# Observations and rewards are normalised (VecNormalize): the envs' rewards are grams of fuel
# per step (tens of grams at most), their observations are scaled but not standardised.
HEVCycle-v0:
  # the reward of the shipped cycle agents (docs/rl.md): every step priced as compare scores it
  env_kwargs:
    cycle: WLTC
    control: split
    objective: soc_corrected
    preview_s: 10
  n_envs: 8
  n_timesteps: !!float 5e5
  policy: MlpPolicy
  normalize: "{'norm_obs': True, 'norm_reward': True, 'gamma': 0.9}"
  n_steps: 256
  batch_size: 512
  gamma: 0.9
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  n_epochs: 10
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-1.0)"

HEVLap-v0:
  env_kwargs:
    chassis: point
    control: split
  n_envs: 4
  n_timesteps: !!float 5e5
  policy: MlpPolicy
  normalize: "{'norm_obs': True, 'norm_reward': True, 'gamma': 0.995}"
  n_steps: 512
  batch_size: 256
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  n_epochs: 10
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]))"
