"""Precision by capability: ``auto`` picks bf16 only where the hardware computes it natively, and
the choice is resolved once, saved with the model and logged with its reason."""

from __future__ import annotations

import pytest
import torch


def test_auto_precision_is_resolved_once_and_saved(tmp_path, monkeypatch) -> None:
    from fake_env import BlockGraspEnv

    from sb3_pushgrasp import PushGraspDQN
    from sb3_pushgrasp.policies.q_network import native_bf16, resolve_precision

    expected = "bf16" if native_bf16() else "fp32"
    assert resolve_precision("auto") == expected
    assert resolve_precision("fp32") == "fp32"
    with pytest.raises(ValueError, match=r"'fp16'.*fp32, bf16, auto"):
        resolve_precision("fp16")
    asked = dict(num_rotations=4, backbone="small", precision="auto")
    model = PushGraspDQN("PushGraspPolicy", BlockGraspEnv(size=16), policy_kwargs=asked)
    assert model.q_net.precision == model.q_net_target.precision == expected
    assert model.policy._get_constructor_parameters()["precision"] == expected
    assert asked["precision"] == "auto"  # the caller's dict is left as it was
    model.save(tmp_path / "model.zip")
    # Loaded where "auto" would choose the other precision, it runs in the one it trained in.
    other = expected == "fp32"
    _stub_capability(monkeypatch, cuda=False, cuda_bf16=False, amx=other, avx512_bf16=other)
    assert resolve_precision("auto") != expected
    assert PushGraspDQN.load(tmp_path / "model.zip").q_net.precision == expected


CAPABILITIES = {  # name: (cuda available, cuda bf16, AMX, AVX512-BF16) -> the auto choice
    "CUDA with bf16": ((True, True, False, False), "bf16", "computes bf16 natively"),
    "CUDA without bf16": ((True, False, True, True), "fp32", "has no native bf16"),
    "CPU with AMX": ((False, False, True, False), "bf16", "this CPU has AMX"),
    "CPU with AVX512-BF16": ((False, False, False, True), "bf16", "this CPU has AVX512-BF16"),
    "CPU without either": ((False, False, False, False), "fp32", "this CPU has no native bf16"),
}


def _stub_capability(monkeypatch, cuda: bool, cuda_bf16: bool, amx: bool, avx512_bf16: bool) -> None:
    """Only the hardware detection is stubbed: torch's CUDA and CPU feature queries."""
    monkeypatch.setattr(torch.cuda, "is_available", lambda: cuda)
    monkeypatch.setattr(torch.cuda, "is_bf16_supported", lambda *args, **kwargs: cuda_bf16)
    monkeypatch.setattr(torch.cuda, "get_device_name", lambda *args, **kwargs: "Stub GPU")
    monkeypatch.setattr(torch.cpu, "_is_amx_tile_supported", lambda: amx)
    monkeypatch.setattr(torch.cpu, "_is_avx512_bf16_supported", lambda: avx512_bf16)


@pytest.mark.parametrize("capability", list(CAPABILITIES))
def test_auto_precision_follows_what_the_hardware_computes_natively(monkeypatch, capability) -> None:
    from sb3_pushgrasp.policies.q_network import precision_choice

    flags, expected, reason = CAPABILITIES[capability]
    _stub_capability(monkeypatch, *flags)
    chosen, why = precision_choice("auto")
    assert chosen == expected and reason in why
    assert precision_choice("fp32") == ("fp32", "asked for")  # forcing either still works
    forced, why = precision_choice("bf16")
    assert forced == "bf16" and (why == "asked for") == (expected == "bf16")  # a warning where it is emulated


def test_cpu_helpers_missing_means_fp32(monkeypatch) -> None:
    from sb3_pushgrasp.policies.q_network import precision_choice

    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    monkeypatch.delattr(torch.cpu, "_is_amx_tile_supported")
    assert precision_choice("auto") == ("fp32", "this torch cannot tell whether the CPU has native bf16")


def test_the_choice_is_logged_once_with_its_reason(monkeypatch, capsys) -> None:
    from fake_env import BlockGraspEnv

    from sb3_pushgrasp import PushGraspDQN

    _stub_capability(monkeypatch, *CAPABILITIES["CPU without either"][0])
    model = PushGraspDQN("PushGraspPolicy", BlockGraspEnv(size=16), verbose=1,
                         policy_kwargs=dict(num_rotations=4, backbone="small"))
    lines = [line for line in capsys.readouterr().out.splitlines() if line.startswith("precision:")]
    assert lines == ["precision: fp32 (this CPU has no native bf16: no AMX, no AVX512-BF16)"]
    assert model.q_net.precision == "fp32"
