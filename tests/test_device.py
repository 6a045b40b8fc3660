"""The device and thread rule every learned agent, the trainer and the pretraining share."""

import pytest
import torch

from agents.device import pick_device, set_threads


def test_cuda_where_there_is_none_is_one_line_naming_the_key(monkeypatch):
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    with pytest.raises(ValueError, match=r"^agent_args\.device='cuda': no CUDA device here \(torch .*\); use cpu or "
                                         r"auto, or install a CUDA build of torch"):
        pick_device("cuda", "agent_args.device")
    with pytest.raises(ValueError, match=r"^device='cuda:1': no CUDA device here"):
        pick_device("cuda:1")
    assert pick_device("auto") == torch.device("cpu") and pick_device("cpu") == torch.device("cpu")


@pytest.mark.parametrize("name", ["tpu", "gpu", "", 3, None, "cuda:x"])
def test_a_device_torch_does_not_name_is_refused(name):
    with pytest.raises(ValueError, match=r"^device=.*: expected cpu, cuda, cuda:N or auto$"):
        pick_device(name)


@pytest.mark.parametrize("threads", [0, -1, 1.5, "2", True])
def test_threads_must_be_a_whole_number_of_at_least_one(threads):
    with pytest.raises(ValueError, match=r"^agent_args\.threads=.*: expected a whole number >= 1$"):
        set_threads(threads, "agent_args.threads")
    before = torch.get_num_threads()
    set_threads(1)
    assert torch.get_num_threads() == 1
    torch.set_num_threads(before)
