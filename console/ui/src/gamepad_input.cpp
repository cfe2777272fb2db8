// GamepadInput: SDL2 GameController polling.
#include "activelight/console/gamepad_input.h"

#include <SDL.h>

#include <cmath>

namespace activelight::console {
namespace {

SDL_GameController* asController(void* p) { return static_cast<SDL_GameController*>(p); }

}  // namespace

GamepadInput::GamepadInput(QObject* parent) : QObject(parent)
{
    // No SDL window exists, so controller events must be delivered regardless of focus.
    SDL_SetHint(SDL_HINT_JOYSTICK_ALLOW_BACKGROUND_EVENTS, "1");
    if (SDL_InitSubSystem(SDL_INIT_GAMECONTROLLER) == 0) {
        sdlReady_ = true;
        openFirst();
    } else {
        initError_ = QString::fromUtf8(SDL_GetError());
    }
    timer_.setInterval(20);
    connect(&timer_, &QTimer::timeout, this, &GamepadInput::poll);
    if (sdlReady_) {
        timer_.start();
    }
}

GamepadInput::~GamepadInput()
{
    closeController();
    if (sdlReady_) {
        SDL_QuitSubSystem(SDL_INIT_GAMECONTROLLER);
    }
}

QString GamepadInput::statusText() const
{
    if (!sdlReady_) {
        return tr("Gamepad unavailable (%1)").arg(initError_);
    }
    if (controller_ == nullptr) {
        return tr("No gamepad");
    }
    return tr("Gamepad: %1 (hold RB to drive)").arg(name_);
}

void GamepadInput::openFirst()
{
    for (int i = 0; i < SDL_NumJoysticks(); ++i) {
        if (!SDL_IsGameController(i)) {
            continue;
        }
        SDL_GameController* c = SDL_GameControllerOpen(i);
        if (c == nullptr) {
            continue;
        }
        controller_ = c;
        instanceId_ = SDL_JoystickInstanceID(SDL_GameControllerGetJoystick(c));
        const char* name = SDL_GameControllerName(c);
        name_ = name ? QString::fromUtf8(name) : tr("game controller");
        emit connectionChanged(true, name_);
        return;
    }
}

void GamepadInput::closeController()
{
    if (controller_ != nullptr) {
        SDL_GameControllerClose(asController(controller_));
        controller_ = nullptr;
        instanceId_ = -1;
        emit connectionChanged(false, name_);
        emit sampled(GamepadSample{});
    }
}

double GamepadInput::axis(int sdlAxis) const
{
    const double v = SDL_GameControllerGetAxis(asController(controller_), static_cast<SDL_GameControllerAxis>(sdlAxis)) / 32767.0;
    if (std::abs(v) < deadZone_) {
        return 0.0;
    }
    // Rescale so that output starts at 0 just outside the dead zone.
    const double sign = v < 0 ? -1.0 : 1.0;
    return sign * std::min(1.0, (std::abs(v) - deadZone_) / (1.0 - deadZone_));
}

void GamepadInput::poll()
{
    SDL_Event event;
    while (SDL_PollEvent(&event) != 0) {
        if (event.type == SDL_CONTROLLERDEVICEADDED && controller_ == nullptr) {
            openFirst();
        } else if (event.type == SDL_CONTROLLERDEVICEREMOVED && event.cdevice.which == instanceId_) {
            closeController();
            openFirst();
        }
    }
    if (controller_ == nullptr) {
        return;
    }
    SDL_GameController* c = asController(controller_);
    GamepadSample sample;
    sample.connected = true;
    sample.deadman = SDL_GameControllerGetButton(c, SDL_CONTROLLER_BUTTON_RIGHTSHOULDER) != 0;
    sample.throttle = -axis(SDL_CONTROLLER_AXIS_LEFTY);   // SDL: up is negative
    sample.steering = -axis(SDL_CONTROLLER_AXIS_RIGHTX);  // left positive
    const bool stopDown = SDL_GameControllerGetButton(c, SDL_CONTROLLER_BUTTON_B) != 0;
    const bool estopDown = SDL_GameControllerGetButton(c, SDL_CONTROLLER_BUTTON_BACK) != 0;
    if (estopDown && !estopWasDown_) {
        emit estopPressed();
    } else if (stopDown && !stopWasDown_) {
        emit stopPressed();
    }
    stopWasDown_ = stopDown;
    estopWasDown_ = estopDown;
    emit sampled(sample);
}

}  // namespace activelight::console
