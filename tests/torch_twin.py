"""The torch twin of a numpy MLP (the same weights), to check that the numpy forward pass players run
computes what torch computed in training."""
import numpy as np
import torch

from il_skills.nets import MLP

ACTIVATIONS = {'tanh': torch.nn.Tanh, 'relu': torch.nn.ReLU}
OUTPUTS = {'linear': lambda t: t, 'sigmoid': torch.sigmoid, 'softmax': lambda t: torch.softmax(t, -1)}


def torch_model(net: MLP) -> torch.nn.Sequential:
    layers = []
    for i, (w, b) in enumerate(zip(net.weights, net.biases)):
        lin = torch.nn.Linear(w.shape[0], w.shape[1])
        with torch.no_grad():
            lin.weight.copy_(torch.from_numpy(w.T.copy()))
            lin.bias.copy_(torch.from_numpy(b.copy()))
        layers.append(lin)
        if i < len(net.weights) - 1:
            layers.append(ACTIVATIONS[net.activation]())
    return torch.nn.Sequential(*layers)


def torch_forward(net: MLP, x: np.ndarray) -> np.ndarray:
    with torch.no_grad():
        z = torch_model(net)((torch.from_numpy(np.asarray(x, np.float32)) - torch.from_numpy(net.mean))
                             / torch.from_numpy(net.std))
        return OUTPUTS[net.output](z).numpy()
